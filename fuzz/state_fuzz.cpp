// libFuzzer target: the CSV-based state files biax reads back — the particle state file
// (common/particle_state.h: `biax render --states`, the frames/states.csv `biax simulate` writes),
// frames/cell.csv, frames/loads.csv and the load logs `biax track --loads` reads, history.csv,
// features.csv and trajectories.csv / groundtruth.csv. One input is offered to every reader.
#include <cstddef>
#include <cstdint>

#include "biax/biaxial/history.h"
#include "biax/common/particle_state.h"
#include "biax/synthetic/render.h"
#include "biax/tracking/feature_io.h"
#include "biax/tracking/kinematics.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = biax::fuzz::scratch_file("state.csv", reinterpret_cast<const char*>(data), size);
  using biax::fuzz::expect_biax_errors_only;
  expect_biax_errors_only("read_particle_states", [&] { (void)biax::read_particle_states(path); });
  expect_biax_errors_only("read_cell_frames", [&] { (void)biax::synthetic::read_cell_frames(path); });
  expect_biax_errors_only("read_load_log", [&] { (void)biax::tracking::read_load_log(path); });
  expect_biax_errors_only("read_history", [&] { (void)biax::biaxial::read_history(path); });
  expect_biax_errors_only("read_features_csv", [&] { (void)biax::tracking::read_features_csv(path); });
  expect_biax_errors_only("read_trajectories_csv", [&] { (void)biax::tracking::read_trajectories_csv(path); });
  return 0;
}
