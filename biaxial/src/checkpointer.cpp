#include "checkpointer.h"

#include <cstdio>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/dem/checkpoint.h"

namespace biax::biaxial::detail {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// protocol.json's checksum: the world file's (dem::checkpoint_checksum) over the compact dump of
// every other field. nlohmann::json keeps keys sorted and prints doubles so that they read back
// to the same value, so the dump of the file as read equals the one written; an edited value
// (one digit of a history row, a servo integral) changes it.
std::string protocol_checksum(nlohmann::json j) {
  j.erase("checksum");
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(dem::checkpoint_checksum(j.dump())));
  return hex;
}

}  // namespace

Checkpointer::Checkpointer(fs::path dir, std::string config_toml, double interval_minutes)
    : dir_(std::move(dir)), config_toml_(std::move(config_toml)), interval_seconds_(interval_minutes * 60.0),
      last_(Clock::now()) {}

bool Checkpointer::due() const {
  return std::chrono::duration<double>(Clock::now() - last_).count() >= interval_seconds_;
}

void Checkpointer::save(const dem::World& world, const ProtocolState& state, double seconds_now) {
  ensure_directory(dir_);
  const std::string world_name = "world-" + std::to_string(world.step) + ".bin";
  dem::save_checkpoint(world, dir_ / world_name);
  ProtocolState copy = state;
  copy.seconds_before = seconds_now;
  nlohmann::json j = to_json(copy);
  j["config_toml"] = config_toml_;
  j["world_step"] = world.step;
  j["world_file"] = world_name;
  j["checksum"] = protocol_checksum(j);
  write_file_atomic(dir_ / "protocol.json", j.dump());
  for (const auto& entry : fs::directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("world-", 0) == 0 && name != world_name) fs::remove(entry.path());
  }
  last_ = Clock::now();
}

Resumed load_protocol_checkpoint(const fs::path& dir, const std::string& config_toml, const fs::path& run_dir) {
  const fs::path protocol = dir / "protocol.json";
  const std::string file = protocol.string();
  if (!fs::exists(protocol)) throw Error(file + ": expected a checkpoint to resume from");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(protocol));
  } catch (const nlohmann::json::exception& e) {
    // e.what() is nlohmann's "[json.exception.parse_error.101] parse error at line 1, column 812:
    // ..." on one line.
    throw Error(file + ": expected a JSON checkpoint, the file is truncated or corrupt (" + e.what() + ")");
  }
  if (!j.is_object() || !j.contains("checksum") || !j["checksum"].is_string())
    throw Error(file + ": expected a checkpoint with a checksum (written by another biax version, or edited)");
  if (j["checksum"].get<std::string>() != protocol_checksum(j))
    throw Error(file + ": checkpoint checksum mismatch (the file was edited or is corrupt); resume is refused");
  Resumed r;
  try {
    if (j.value("config_toml", std::string()) != config_toml)
      throw Error(file + ": the configuration differs from the interrupted run's (see " +
                  (run_dir / "config.toml").string() + "); resume with the same configuration");
    r.state = protocol_state_from_json(j, file);
    // Checked before anything is written: resuming a finished run would append to its history.
    if (r.state.phase == Phase::Done)
      throw Error(run_dir.string() + ": expected an interrupted run to resume, this one is complete (see " +
                  (run_dir / "summary.json").string() + ")");
    r.world = dem::load_checkpoint(dir / j.at("world_file").get<std::string>());
  } catch (const nlohmann::json::exception& e) {
    throw Error(file + ": " + e.what());
  }
  return r;
}

}  // namespace biax::biaxial::detail
