// Issue 16, crash consistency: `biax simulate` killed with SIGKILL at seeded random moments (no
// chance to clean up) and resumed, as often as it takes, writes the uninterrupted run's
// history.csv bit for bit.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <random>
#include <string>
#include <thread>

#include "biax/common/atomic_file.h"
#include "../cli_run.h"
#include "../cli_run.h"
#include "../temp_dir.h"

namespace biax::biaxial {
namespace {

using testing::start_biax;
using testing::wait_or_kill;

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

TEST(CrashConsistency, SimulateKilledAtRandomMomentsResumesBitForBit) {
  const fs::path dir = biax::testing::temp_path("crash");
  fs::remove_all(dir);
  fs::create_directories(dir);
  // A checkpoint every ~0.1 s, so that most kills find one; one thread, for bit-identical sums.
  const std::string config = std::string(BIAX_SOURCE_DIR) + "/examples/biaxial_quick.toml" +
                             " --set output.checkpoint_minutes=0.001 --set output.figures=false" +
                             " --set loading.final_shear_strain=0.1";
  const auto t0 = Clock::now();
  ASSERT_TRUE(wait_or_kill(start_biax("simulate " + config + " --out " + (dir / "clean").string()), 600));
  const double clean_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  const std::string clean = read_file(dir / "clean" / "history.csv");
  ASSERT_GT(clean.size(), 1000u);

  int total_kills = 0, resumes = 0;
  for (unsigned seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> moment(0.05, 0.8);
    const fs::path run = dir / ("killed_" + std::to_string(seed));
    // The first start, then resumes, each killed at a random moment of a clean run's length,
    // until one finishes (at most 8 kills: each resume gets further, from its last checkpoint).
    // Seeds 1 and 2 kill the first start a random while after its first checkpoint (so that a
    // resume is always tested, however loaded the machine); seed 3 at a random moment from its
    // start (often before any checkpoint: the restart path).
    const fs::path first_checkpoint = seed < 3 ? run / "checkpoint" / "protocol.json" : fs::path();
    bool finished = wait_or_kill(start_biax("simulate " + config + " --out " + run.string()),
                                 (seed < 3 ? 0.3 : 1.0) * moment(rng) * clean_seconds, first_checkpoint);
    int kills = finished ? 0 : 1;
    // Killed after its last file (summary.json) but before it exited: complete.
    auto complete = [&] { return fs::exists(run / "summary.json"); };
    finished = finished || complete();
    while (!finished && kills < 8) {
      // Killed before the first checkpoint: nothing to resume; the same command starts afresh.
      const bool resumable = fs::exists(run / "checkpoint" / "protocol.json");
      const std::string args = resumable ? "simulate --resume " + run.string() : "simulate " + config + " --out " + run.string();
      resumes += resumable;
      finished = wait_or_kill(start_biax(args), kills < 3 ? moment(rng) * clean_seconds : 600);
      kills += finished ? 0 : 1;
      finished = finished || complete();
    }
    ASSERT_TRUE(finished) << "never finished after " << kills << " kills";
    total_kills += kills;
    EXPECT_TRUE(read_file(run / "history.csv") == clean) << "history.csv differs from the uninterrupted run";
  }
  // A run may end before its kill comes (it was faster than the clean one); over the seeds, kills
  // must have landed and some of them been resumed from a checkpoint.
  EXPECT_GE(total_kills, 2);
  EXPECT_GE(resumes, 1);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace biax::biaxial
