#pragma once
// Shared by the libFuzzer targets: what counts as a finding, and a scratch folder for readers that
// take a path.
//
// A reader may refuse its input by throwing biax::Error (the one-line error the CLI prints); that
// is the normal outcome for most fuzz inputs. Anything else that escapes — std::out_of_range,
// a nlohmann or toml++ exception, std::bad_alloc — is a finding: the CLI would print "internal
// error" instead of naming the file. The target aborts so libFuzzer saves the input.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <typeinfo>

#include "biax/common/error.h"

namespace biax::fuzz {

template <class F>
void expect_biax_errors_only(const char* what, F&& body) {
  try {
    body();
  } catch (const biax::Error&) {
    // Refused with a user-facing message: fine.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "FINDING: %s let a non-biax exception escape: %s: %s\n", what, typeid(e).name(), e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "FINDING: %s let a non-std exception escape\n", what);
    std::abort();
  }
}

// A folder of this process's own (several fuzz jobs may run at once), removed at exit.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = std::filesystem::temp_directory_path() / ("biax_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(std::filesystem::temp_directory_path() / ("biax_fuzz_" + std::to_string(::getpid())), ec);
    });
    return d;
  }();
  return dir;
}

// Writes `bytes` to scratch_dir()/name and returns the path.
inline std::filesystem::path scratch_file(const std::string& name, const char* data, std::size_t size) {
  const std::filesystem::path p = scratch_dir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(data, static_cast<std::streamsize>(size));
  return p;
}

}  // namespace biax::fuzz
