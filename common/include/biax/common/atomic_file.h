#pragma once
// Output that is never left half-written: data goes to "<path>.tmp-<pid>" and is renamed onto
// <path> only by commit(). A writer destroyed without commit() (an exception, a stop) removes
// its temporary file, so a reader never sees a truncated table that looks complete.
//
// Only a regular file is ever replaced. What else may be at the path:
//  - a symbolic link is followed: its final target (a regular file, or a new one) is replaced in
//    the target's own folder, and the link stays;
//  - a character device or a FIFO (/dev/stdout, /dev/null, a named pipe), or anything under /dev/
//    or /proc/ (/dev/stdout redirected to a file), is written in place:
//    streaming into it is what the user asked for, and renaming onto it would destroy it
//    (/dev/full then fails with "write failed", as it should);
//    /dev/stdout, /dev/stderr and /dev/fd/N go to the process's own descriptor (reopening them
//    by name would start at offset 0 of a redirected file, over what the process wrote there);
//  - a directory, a block device or a socket is refused with a one-line error.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

namespace biax {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path, bool binary = false);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return descriptor_ >= 0 ? static_cast<std::ostream&>(buffer_) : out_; }
  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& temporary_path() const { return tmp_path_; }
  // Flushes, checks the stream and renames onto the final path. Throws biax::Error on failure.
  void commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path target_;  // path_, or a symbolic link's final target
  std::filesystem::path tmp_path_;
  std::ofstream out_;
  bool committed_ = false;
  bool in_place_ = false;  // a device or a FIFO: written directly, nothing to rename
  int descriptor_ = -1;    // /dev/stdout, /dev/stderr, /dev/fd/N: written to that descriptor at commit
  std::ostringstream buffer_;
};

// Writes the whole of `contents` to `path` atomically.
void write_file_atomic(const std::filesystem::path& path, std::string_view contents,
                       bool binary = false);

// Creates `dir` (and parents) or throws biax::Error naming it.
void ensure_directory(const std::filesystem::path& dir);

// Reads a whole file or throws biax::Error naming it.
std::string read_file(const std::filesystem::path& path);

}  // namespace biax
