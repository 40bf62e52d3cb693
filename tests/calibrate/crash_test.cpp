// Issue 16, crash consistency of `biax calibrate` and its run store: a calibration killed with
// SIGKILL at seeded random moments and started again (the same command: the stored runs are
// reused, a run cut short is run again) ends with the uninterrupted calibration's numbers.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "biax/common/atomic_file.h"
#include "../cli_run.h"
#include "reduced_lab.h"
#include "../temp_dir.h"

namespace biax::calibrate {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

using testing::start_biax;
using testing::wait_or_kill;

TEST(CrashConsistency, CalibrateKilledAtRandomMomentsEndsWithTheSameResult) {
  const fs::path root = biax::testing::temp_path("calibrate_crash");
  fs::remove_all(root);
  // The experiment: a DEM run at a hidden G, with its true rotations.
  reduced_lab::make_reduced_experiment(root, reduced_lab::kHiddenShearModulus);

  std::string args = "calibrate " + (root / "experiment").string();
  for (const auto& s : reduced_lab::kReducedModel) args += " --set " + s;
  args += " --set output.frame_interval=0 --set calibration.grid_end=0.08 --set validation.cs_window_start=0.05"
          " --set validation.cs_window_end=0.08 --out ";
  const auto t0 = Clock::now();
  ASSERT_TRUE(wait_or_kill(start_biax(args + (root / "clean").string()), 900));
  const double clean_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  const nlohmann::json clean = nlohmann::json::parse(read_file(root / "clean" / "calibration.json"));

  int kills = 0;
  for (unsigned seed : {1u, 2u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    // Moments within the first 40 % of the clean run's time: the clean run may have shared the
    // machine with more load than these (a kill at 70 % of it once came after the end).
    std::uniform_real_distribution<double> moment(0.05, 0.4);
    const std::string out = (root / ("killed_" + std::to_string(seed))).string();
    bool finished = false;
    // Two kills at random moments, then the same command to the end.
    for (int attempt = 0; attempt < 3 && !finished; ++attempt) {
      finished = wait_or_kill(start_biax(args + out), attempt < 2 ? moment(rng) * clean_seconds : 900);
      if (!finished) ++kills;
      finished = finished || fs::exists(fs::path(out) / "calibration.json");
    }
    ASSERT_TRUE(finished);
    const nlohmann::json killed = nlohmann::json::parse(read_file(fs::path(out) / "calibration.json"));
    // The numbers, not the timings: the estimate, its sigma and every run's cost.
    ASSERT_TRUE(clean.contains("G") && killed.contains("G")) << clean.dump().substr(0, 400);
    EXPECT_EQ(killed["G"], clean["G"]);
    EXPECT_EQ(killed["G_sigma"], clean["G_sigma"]);
    ASSERT_EQ(killed["runs"].size(), clean["runs"].size());
    for (std::size_t r = 0; r < clean["runs"].size(); ++r)
      EXPECT_EQ(killed["runs"][r]["cost"], clean["runs"][r]["cost"]) << "run " << r;
  }
  EXPECT_GE(kills, 2) << "the kills came too late to interrupt anything";
  fs::remove_all(root);
}

}  // namespace
}  // namespace biax::calibrate
