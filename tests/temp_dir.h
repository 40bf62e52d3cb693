#pragma once
// One temporary folder per test: biax_<name>_<pid> under the system's temporary directory, so
// that ctest -j, two checkouts' suites and a crashed earlier run never share one. Created empty;
// removed with everything in it when the object goes out of scope (keep it alive while the test
// reads what it wrote).
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace biax::testing {

inline std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("biax_" + name + "_" + std::to_string(::getpid()));
}

// The one folder that several test processes share on purpose (a run made once for all of them,
// a lock file): biax_<name>, without the pid. The name says what makes it change (e.g. the biax
// binary's time stamp).
inline std::filesystem::path shared_temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("biax_" + name);
}

class TempDir {
 public:
  explicit TempDir(const std::string& name) : path_(temp_path(name)) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& child) const { return path_ / child; }

 private:
  std::filesystem::path path_;
};

}  // namespace biax::testing
