// Issue 28, what a run leaves in its folder: a second run into the same folder at once is refused
// (the folder lock), a fresh run removes the old run's results before it writes its configuration,
// a failed run leaves nothing, and a sample too large for the machine or too small to carry a
// force chain is refused before anything is allocated.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "biax/biaxial/config.h"
#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "../cli_run.h"
#include "../temp_dir.h"

namespace biax::biaxial {
namespace {

namespace fs = std::filesystem;
using biax::testing::expect_one_line_error;
using biax::testing::run_biax;

fs::path scratch(const std::string& name) {
  const fs::path dir = biax::testing::temp_path("folder_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

const std::string kQuick = std::string(BIAX_SOURCE_DIR) + "/examples/biaxial_quick.toml";

std::string config_error(const std::vector<std::string>& overrides) {
  try {
    (void)load_biaxial_config(kQuick, overrides);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(SampleSize, ARunawaySampleIsRefusedBeforeAnythingIsAllocated) {
  // 1e9 rods (the quick box scaled to hold them), and a box 1e6 m wide: terabytes.
  for (const std::string& o : {std::string("sample.particle_count=1000000000"), std::string("sample.box_width=1e6")}) {
    const std::string m = config_error({o});
    EXPECT_NE(m.find(o.substr(0, o.find('='))), std::string::npos) << m;
    EXPECT_NE(m.find("this machine has"), std::string::npos) << m;
    EXPECT_NE(m.find("TB"), std::string::npos) << m;
  }
  EXPECT_EQ(config_error({"sample.particle_count=2000"}), "");  // a large but real sample
}

TEST(SampleSize, TooFewRodsToCarryAForceChainAreRefused) {
  const std::string m = config_error({"sample.particle_count=1"});
  EXPECT_NE(m.find("sample.particle_count"), std::string::npos) << m;
  EXPECT_NE(m.find("force chains"), std::string::npos) << m;
  EXPECT_EQ(config_error({"sample.particle_count=60"}), "");  // ~4 big rods across: enough
}

TEST(SimulateFolder, ASecondRunIntoTheSameFolderAtOnceIsRefused) {
  const fs::path dir = scratch("lock");
  const fs::path out = dir / "run";
  // The first run holds the folder from its start to its end (a few seconds at 0.5 % of shear).
  const pid_t first = biax::testing::start_biax("simulate " + kQuick + " --out " + out.string() +
                                                " --set loading.final_shear_strain=0.3 --set output.figures=false");
  // Wait until the first run holds the lock (a flock of the test's own fails), however slow the machine.
  for (;;) {
    const int fd = ::open((out / ".biax-output.lock").c_str(), O_RDONLY);
    const bool held = fd >= 0 && ::flock(fd, LOCK_EX | LOCK_NB) != 0;
    if (fd >= 0) ::close(fd);
    if (held) break;
    usleep(2000);
  }
  const auto second = run_biax("simulate " + kQuick + " --out " + out.string(), dir);
  expect_one_line_error(second, "another biax is writing this folder");
  EXPECT_FALSE(biax::testing::wait_or_kill(first, 0.0));  // the first is still running: killed now
  fs::remove_all(dir);
}

TEST(SimulateFolder, AFreshRunRemovesTheOldResultsBeforeWritingItsConfiguration) {
  const fs::path dir = scratch("stale");
  const fs::path out = dir / "run";
  ASSERT_EQ(run_biax("simulate " + kQuick + " --out " + out.string() + " --set output.figures=false", dir).exit_code, 0);
  ASSERT_TRUE(fs::exists(out / "summary.json"));
  // Another sigma3 into the same folder, stopped at 0.1 % of shear (as a kill would leave it):
  // what is there now belongs to the new run only.
  ASSERT_EQ(run_biax("simulate " + kQuick + " --out " + out.string() + " --set loading.sigma3=19.6e3 --stop-at 0.001", dir)
                .exit_code,
            0);
  EXPECT_NE(read_file(out / "config.toml").find("sigma3 = 19600"), std::string::npos);
  EXPECT_FALSE(fs::exists(out / "summary.json"));  // the old run's
  EXPECT_FALSE(fs::exists(out / "history.csv"));
  EXPECT_FALSE(fs::exists(out / "figures"));
  EXPECT_TRUE(fs::exists(out / "checkpoint"));  // the new run's, to resume from
  fs::remove_all(dir);
}

TEST(SimulateFolder, AFailedRunLeavesNothing) {
  const fs::path dir = scratch("failed");
  // sigma3 near the contact law's bound: the isotropic compression goes unstable within a second,
  // before any checkpoint.
  const auto r = run_biax("simulate " + kQuick + " --out " + (dir / "run").string() + " --set loading.sigma3=8e6", dir);
  expect_one_line_error(r, "went unstable");
  EXPECT_FALSE(fs::exists(dir / "run"));
  // Into a folder that held a user's file and what a study puts beside its runs (log.txt,
  // input.toml: biax's names, but not this command's): they stay, nothing of the run does.
  fs::create_directories(dir / "mine");
  for (const char* f : {"notes.txt", "log.txt", "input.toml"}) write_file_atomic(dir / "mine" / f, "mine");
  (void)run_biax("simulate " + kQuick + " --out " + (dir / "mine").string() + " --set loading.sigma3=8e6", dir);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir / "mine")) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"input.toml", "log.txt", "notes.txt"}));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace biax::biaxial
