#include "biax/common/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>
#include <system_error>

#include "biax/common/error.h"

namespace biax {

namespace {

// The path an output really goes to: a symbolic link's final target (resolved link by link, so a
// dangling link names the file to create), else the path itself.
std::filesystem::path resolve_output(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  fs::path p = path;
  for (int depth = 0; depth < 40; ++depth) {
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(p, ec);
    if (ec || st.type() != fs::file_type::symlink) return p;
    const fs::path target = fs::read_symlink(p, ec);
    if (ec) throw Error(path.string() + ": cannot read the symbolic link: " + ec.message());
    p = target.is_absolute() ? target : p.parent_path() / target;
  }
  throw Error(path.string() + ": expected an output path, found a loop of symbolic links");
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path path, bool binary) : path_(std::move(path)) {
  namespace fs = std::filesystem;
  const std::string name = path_.string();
  if (name == "/dev/stdout" || name == "/proc/self/fd/1") descriptor_ = 1;
  else if (name == "/dev/stderr" || name == "/proc/self/fd/2") descriptor_ = 2;
  else if (name.rfind("/dev/fd/", 0) == 0 && name.size() > 8 && name.find_first_not_of("0123456789", 8) == std::string::npos)
    descriptor_ = std::stoi(name.substr(8));
  if (descriptor_ >= 0) {
    in_place_ = true;
    return;
  }
  const fs::path target = resolve_output(path_);
  std::error_code ec;
  const fs::file_status st = fs::status(target, ec);
  std::ios::openmode mode = std::ios::out | std::ios::trunc;
  if (binary) mode |= std::ios::binary;
  switch (ec ? fs::file_type::not_found : st.type()) {
    case fs::file_type::not_found:
      break;
    case fs::file_type::regular:
      // /dev/stdout when stdout is redirected to a file: write through the shell's descriptor,
      // never replace the file it has open.
      in_place_ = path_.string().rfind("/dev/", 0) == 0 || path_.string().rfind("/proc/", 0) == 0;
      break;
    case fs::file_type::character:
    case fs::file_type::fifo:
      in_place_ = true;
      break;
    case fs::file_type::directory:
      throw Error(path_.string() + ": expected a file to write, found a directory");
    default:
      throw Error(path_.string() + ": expected a regular file or a new path to write, found a " +
                  (st.type() == fs::file_type::block ? std::string("block device") :
                   st.type() == fs::file_type::socket ? std::string("socket") : std::string("special file")) +
                  " (refused: it would be replaced)");
  }
  if (in_place_) {
    tmp_path_ = target;
    out_.open(target, std::ios::out | (binary ? std::ios::binary : std::ios::openmode{}));
  } else {
    target_ = target;
    tmp_path_ = target;
    tmp_path_ += ".tmp-" + std::to_string(::getpid());
    out_.open(tmp_path_, mode);
  }
  if (!out_) throw Error(path_.string() + ": cannot open for writing");
}

AtomicFile::~AtomicFile() {
  if (!committed_ && !in_place_) {
    out_.close();
    std::error_code ignored;
    std::filesystem::remove(tmp_path_, ignored);
  }
}

void AtomicFile::commit() {
  if (descriptor_ >= 0) {
    const std::string bytes = buffer_.str();
    for (std::size_t done = 0; done < bytes.size();) {
      const ssize_t n = ::write(descriptor_, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw Error(path_.string() + ": write failed: " + std::strerror(errno));
      done += static_cast<std::size_t>(n);
    }
    committed_ = true;
    return;
  }
  out_.flush();
  if (!out_) throw Error(path_.string() + ": write failed (disk full?)");
  out_.close();
  if (in_place_) {
    committed_ = true;
    return;
  }
  std::error_code ec;
  std::filesystem::rename(tmp_path_, target_, ec);
  if (ec) throw Error(path_.string() + ": cannot rename temporary file: " + ec.message());
  committed_ = true;
}

void write_file_atomic(const std::filesystem::path& path, std::string_view contents, bool binary) {
  AtomicFile file(path, binary);
  file.stream().write(contents.data(), static_cast<std::streamsize>(contents.size()));
  file.commit();
}

void ensure_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw Error(dir.string() + ": cannot create output directory" +
                (ec ? ": " + ec.message() : std::string()));
}

std::string read_file(const std::filesystem::path& path) {
  // A folder opens as a stream on Linux, and its "size" is then a huge number (std::bad_alloc).
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error(path.string() + ": is a directory, expected a file");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error(path.string() + ": cannot open for reading");
  // One read of the whole file into its final buffer (frames are ~1 MB each, read per frame).
  const std::streamoff size = in.tellg();
  if (size < 0) throw Error(path.string() + ": cannot tell the file's size (expected a regular file)");
  std::string bytes(size > 0 ? static_cast<std::size_t>(size) : 0, '\0');
  in.seekg(0);
  if (size > 0 && !in.read(bytes.data(), size)) throw Error(path.string() + ": cannot read the file");
  return bytes;
}

}  // namespace biax
