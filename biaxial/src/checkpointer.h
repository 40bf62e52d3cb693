#pragma once
// The run's checkpoint in <out>/checkpoint/: world-<step>.bin (dem/checkpoint.h) and
// protocol.json (the protocol state, the configuration, and the name of its world file).
#include <chrono>
#include <filesystem>
#include <string>

#include "biax/dem/world.h"
#include "protocol_state.h"

namespace biax::biaxial::detail {

class Checkpointer {
 public:
  Checkpointer(std::filesystem::path dir, std::string config_toml, double interval_minutes);

  // True once checkpoint_minutes of wall clock have passed since the last save.
  bool due() const;

  // The world goes to world-<step>.bin first, then protocol.json names it: a stop between the two
  // leaves the previous pair intact. `seconds_now` is the run's wall clock so far.
  void save(const dem::World& world, const ProtocolState& state, double seconds_now);

 private:
  std::filesystem::path dir_;
  std::string config_toml_;
  double interval_seconds_;
  std::chrono::steady_clock::time_point last_;
};

struct Resumed {
  ProtocolState state;
  dem::World world;
};

// Reads <dir>/protocol.json and its world file. Throws biax::Error (naming the file) when there is
// no checkpoint, when it was written with another configuration than `config_toml`, or when the
// run it belongs to is complete (resuming it would append to a finished history).
Resumed load_protocol_checkpoint(const std::filesystem::path& dir, const std::string& config_toml,
                                 const std::filesystem::path& run_dir);

}  // namespace biax::biaxial::detail
