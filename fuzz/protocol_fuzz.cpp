// libFuzzer target: the biaxial run's checkpoint/protocol.json reader (biaxial/src/checkpointer.h
// load_protocol_checkpoint, what `biax simulate --resume` calls), with a valid world file beside
// it. protocol.json carries a checksum over its other fields; when the input is a JSON object the
// target sets the right checksum and names the world file, so the fuzzer reaches the field
// reader (protocol_state_from_json) and not only the checksum test. The configuration expected is
// the file's own config_toml (a mismatch is refused before the fields are read).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "biax/dem/checkpoint.h"
#include "biax/dem/world.h"
#include "checkpointer.h"
#include "fuzz_util.h"

namespace {

std::string checksum_of(nlohmann::json j) {
  j.erase("checksum");
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(biax::dem::checkpoint_checksum(j.dump())));
  return hex;
}

const std::filesystem::path& checkpoint_dir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = biax::fuzz::scratch_dir() / "checkpoint";
    std::filesystem::create_directories(d);
    biax::dem::save_checkpoint(biax::dem::World{}, d / "world-0.bin");
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path& dir = checkpoint_dir();
  std::string text(reinterpret_cast<const char*>(data), size);
  std::string config_toml;
  // Malformed JSON is passed as it is: the reader's own parse must refuse it with one line.
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (!j.is_discarded() && j.is_object()) {
    j["world_file"] = "world-0.bin";
    if (j.contains("config_toml") && j["config_toml"].is_string()) config_toml = j["config_toml"].get<std::string>();
    j["checksum"] = checksum_of(j);
    text = j.dump();
  }
  biax::fuzz::scratch_file("checkpoint/protocol.json", text.data(), text.size());
  biax::fuzz::expect_biax_errors_only("load_protocol_checkpoint", [&] {
    (void)biax::biaxial::detail::load_protocol_checkpoint(dir, config_toml, biax::fuzz::scratch_dir());
  });
  return 0;
}
