// libFuzzer target: the DEM world checkpoint reader (dem/checkpoint.h load_checkpoint), the
// world-<step>.bin that `biax simulate --resume` loads. The file ends with an FNV-1a checksum of
// everything before it; a random input would only ever test the checksum, so the target appends
// the right one: the input is the file without its last 8 bytes, and the fuzzer explores the
// format's structure (magic, version, every size and array).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "biax/dem/checkpoint.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string file(reinterpret_cast<const char*>(data), size);
  const std::uint64_t sum = biax::dem::checkpoint_checksum(file);
  file.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  const auto path = biax::fuzz::scratch_file("world.bin", file.data(), file.size());
  biax::fuzz::expect_biax_errors_only("load_checkpoint", [&] {
    const biax::dem::World world = biax::dem::load_checkpoint(path);
    (void)world.size();
  });
  return 0;
}
