// Inputs the fuzz targets (fuzz/) found, kept as tests: each was a crash or sanitizer report.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <string>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/dem/checkpoint.h"
#include "../temp_dir.h"

using namespace biax::dem;
namespace fs = std::filesystem;

// fuzz/checkpoint_fuzz.cpp, ASan "requested allocation size 0x1c800000000 exceeds maximum
// supported size": the shape and wall counts were not bounded by the file's size, so a file with
// a valid checksum and a count of 2^40 asked for terabytes (std::bad_alloc, not a biax::Error).
TEST(FuzzRegression, ACheckpointShapeCountBeyondTheFileIsRefused) {
  const fs::path path = (biax::testing::temp_path("dem_fuzz") += ".bin");
  save_checkpoint(World{}, path);
  std::string bytes = biax::read_file(path);
  World w;
  const std::size_t shape_count_at = 8 + 4 + sizeof(w.material) + sizeof(w.options);
  const std::uint64_t huge = 1ULL << 40;
  std::memcpy(bytes.data() + shape_count_at, &huge, sizeof huge);
  bytes.resize(bytes.size() - 8);
  const std::uint64_t sum = checkpoint_checksum(bytes);
  bytes.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  biax::write_file_atomic(path, bytes, true);
  try {
    (void)load_checkpoint(path);
    FAIL() << "accepted";
  } catch (const biax::Error& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt checkpoint (array size)"), std::string::npos) << e.what();
  }
  fs::remove(path);
}

// fuzz/checkpoint_fuzz.cpp, "load_checkpoint let a non-biax exception escape:
// std::length_error: basic_string::_M_replace": a string length near 2^64 wrapped the bounds test
// (pos + n > size). The input is the fuzzer's, kept in the seed corpus; the test appends the
// checksum as the fuzz target does.
TEST(FuzzRegression, ACheckpointStringLengthNear2To64IsATruncation) {
  std::string bytes = biax::read_file(BIAX_SOURCE_DIR "/fuzz/corpus/checkpoint/regression_string_length.bin");
  const std::uint64_t sum = checkpoint_checksum(bytes);
  bytes.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  const fs::path path = (biax::testing::temp_path("dem_fuzz_string") += ".bin");
  biax::write_file_atomic(path, bytes, true);
  try {
    (void)load_checkpoint(path);
    FAIL() << "accepted";
  } catch (const biax::Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated checkpoint"), std::string::npos) << e.what();
  }
  fs::remove(path);
}
