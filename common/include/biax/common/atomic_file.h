#pragma once
// Output that is never left half-written: data goes to "<path>.tmp-<pid>" and is renamed onto
// <path> only by commit(). A writer destroyed without commit() (an exception, a stop) removes
// its temporary file, so a reader never sees a truncated table that looks complete.
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace biax {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path, bool binary = false);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return out_; }
  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& temporary_path() const { return tmp_path_; }
  // Flushes, checks the stream and renames onto the final path. Throws biax::Error on failure.
  void commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path tmp_path_;
  std::ofstream out_;
  bool committed_ = false;
};

// Writes the whole of `contents` to `path` atomically.
void write_file_atomic(const std::filesystem::path& path, std::string_view contents,
                       bool binary = false);

// Creates `dir` (and parents) or throws biax::Error naming it.
void ensure_directory(const std::filesystem::path& dir);

// Reads a whole file or throws biax::Error naming it.
std::string read_file(const std::filesystem::path& path);

}  // namespace biax
