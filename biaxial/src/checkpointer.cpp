#include "checkpointer.h"

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/dem/checkpoint.h"

namespace biax::biaxial::detail {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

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
  write_file_atomic(dir_ / "protocol.json", j.dump());
  for (const auto& entry : fs::directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("world-", 0) == 0 && name != world_name) fs::remove(entry.path());
  }
  last_ = Clock::now();
}

Resumed load_protocol_checkpoint(const fs::path& dir, const std::string& config_toml, const fs::path& run_dir) {
  const fs::path protocol = dir / "protocol.json";
  if (!fs::exists(protocol)) throw Error(protocol.string() + ": expected a checkpoint to resume from");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(protocol));
  } catch (const nlohmann::json::exception& e) {
    throw Error(protocol.string() + ": expected a JSON checkpoint (" + e.what() + ")");
  }
  if (j.value("config_toml", std::string()) != config_toml)
    throw Error(protocol.string() + ": the configuration differs from the interrupted run's (see " +
                (run_dir / "config.toml").string() + "); resume with the same configuration");
  Resumed r;
  r.state = protocol_state_from_json(j, protocol.string());
  // Checked before anything is written: resuming a finished run would append to its history.
  if (r.state.phase == Phase::Done)
    throw Error(run_dir.string() + ": expected an interrupted run to resume, this one is complete (see " +
                (run_dir / "summary.json").string() + ")");
  r.world = dem::load_checkpoint(dir / j.at("world_file").get<std::string>());
  return r;
}

}  // namespace biax::biaxial::detail
