#include "biax/common/atomic_file.h"

#include <unistd.h>

#include <sstream>
#include <system_error>

#include "biax/common/error.h"

namespace biax {

AtomicFile::AtomicFile(std::filesystem::path path, bool binary) : path_(std::move(path)) {
  tmp_path_ = path_;
  tmp_path_ += ".tmp-" + std::to_string(::getpid());
  std::ios::openmode mode = std::ios::out | std::ios::trunc;
  if (binary) mode |= std::ios::binary;
  out_.open(tmp_path_, mode);
  if (!out_) throw Error(path_.string() + ": cannot open for writing");
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ignored;
    std::filesystem::remove(tmp_path_, ignored);
  }
}

void AtomicFile::commit() {
  out_.flush();
  if (!out_) throw Error(path_.string() + ": write failed (disk full?)");
  out_.close();
  std::error_code ec;
  std::filesystem::rename(tmp_path_, path_, ec);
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
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error(path.string() + ": cannot open for reading");
  // One read of the whole file into its final buffer (frames are ~1 MB each, read per frame).
  const std::streamoff size = in.tellg();
  std::string bytes(size > 0 ? static_cast<std::size_t>(size) : 0, '\0');
  in.seekg(0);
  if (size > 0 && !in.read(bytes.data(), size)) throw Error(path.string() + ": cannot read the file");
  return bytes;
}

}  // namespace biax
