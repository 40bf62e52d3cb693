// The quick configuration end to end (examples/biaxial_quick.toml: ~220 disks to eps_s = 5 %),
// with the invariants a biaxial test must keep, and resume equality.
#include <gtest/gtest.h>

#include <memory>

#include <cmath>
#include <filesystem>

#include <unistd.h>

#include "biax/biaxial/config.h"
#include "biax/biaxial/history.h"
#include "biax/biaxial/protocol.h"
#include "biax/common/atomic_file.h"
#include "biax/common/config.h"
#include "biax/common/error.h"
#include "quick_config.h"

namespace biax::biaxial {
namespace {

namespace fs = std::filesystem;

using Loaded = testing::QuickSetup;
Loaded quick(const std::string& out, const std::vector<std::string>& overrides = {}) {
  return testing::quick_setup(out, overrides);
}

class QuickRun : public ::testing::Test {
 protected:
  // One run for the whole suite, owned here and released after its last test.
  struct Shared {
    BiaxialSummary summary;
    std::vector<HistoryRow> history;
    fs::path dir;
  };
  static void SetUpTestSuite() {
    Loaded l = quick("quick_run");
    BiaxialSummary summary = run_biaxial(l.config, l.options);
    shared_ = std::make_unique<Shared>(Shared{summary, read_history(l.options.out_dir / "history.csv"), l.options.out_dir});
    summary_ = &shared_->summary;
    history_ = &shared_->history;
    dir_ = &shared_->dir;
  }
  static void TearDownTestSuite() { shared_.reset(); }
  static inline std::unique_ptr<Shared> shared_;
  static inline const BiaxialSummary* summary_ = nullptr;
  static inline const std::vector<HistoryRow>* history_ = nullptr;
  static inline const fs::path* dir_ = nullptr;
};

TEST_F(QuickRun, GeneratorReachesTargetVoidRatio) {
  // Expansion fills the box to e = 0.2 exactly in solid area; the consolidation overlaps and wall
  // movement at sigma3 change it by the Hertz overlaps (~1 % of a radius): a few hundredths.
  EXPECT_NEAR(summary_->void_ratio_generated, 0.2, 0.02);
  EXPECT_NEAR(summary_->void_ratio_achieved, 0.2, 0.03);
  EXPECT_TRUE(summary_->isotropic_converged);
}

TEST_F(QuickRun, Sigma3HeldAndStrainMonotone) {
  ASSERT_GT(history_->size(), 40u);
  for (std::size_t i = 1; i < history_->size(); ++i) {
    const HistoryRow& r = (*history_)[i];
    EXPECT_GT(r.eps_s, (*history_)[i - 1].eps_s) << "row " << i;
    EXPECT_GE(r.eps_1, (*history_)[i - 1].eps_1) << "row " << i;  // the top wall only moves down
    // The servo with integral action keeps sigma_3 within 2 % (a warning beyond 1 %); the
    // residual is the wall's response to individual contact rearrangements in a small sample.
    if (r.eps_s > 0.01) {
      EXPECT_NEAR(r.sigma_3 / 39.2e3, 1.0, 0.02) << "row " << i;
    }
  }
  EXPECT_LT(summary_->max_sigma3_deviation, 0.02);
}

TEST_F(QuickRun, NoNaNAndSaneMicromechanics) {
  double previous_r_m = 0;
  for (const HistoryRow& r : *history_) {
    for (double v : {r.eps_1, r.eps_3, r.sigma_1, r.sigma_3, r.q_over_p, r.void_ratio, r.r_m, r.z_m,
                     r.rotation_ratio, r.kinetic_energy, r.lw_sigma_xx, r.lw_sigma_yy})
      ASSERT_TRUE(std::isfinite(v));
    // A jammed 2D packing has Z^m between isostatic frictional (3) and frictionless (4) values,
    // give or take rattler fluctuations.
    EXPECT_GT(r.z_m, 2.5);
    EXPECT_LT(r.z_m, 4.5);
    EXPECT_GE(r.r_m, 0);
    previous_r_m = r.r_m;
  }
  EXPECT_GT(previous_r_m, history_->at(history_->size() / 2).r_m);  // r_m grows with shear
  EXPECT_GT(history_->back().q_over_p, 0.3);                        // the sample mobilises strength
  EXPECT_LT(summary_->max_inertial_number, 1e-3);
  // Love-Weber average stress and the boundary stresses describe the same assembly: the
  // vertical ones agree within the wall-friction effect (~20 %).
  EXPECT_NEAR(history_->back().lw_sigma_yy / history_->back().sigma_1, 1.0, 0.2);
}

TEST_F(QuickRun, WritesItsOutputs) {
  for (const char* f : {"history.csv", "summary.json", "config.toml", "frames/states.csv", "frames/loads.csv",
                        "figures/stress_strain.png", "figures/rotation_map.png", "figures/force_chains.png",
                        "snapshots/state_eps_s_005.0.csv", "snapshots/particles_eps_s_000.0.vtp"})
    EXPECT_TRUE(fs::exists(*dir_ / f)) << f;
}

TEST(QuickRunResume, InterruptedAndResumedRunEqualsUninterrupted) {
  const std::vector<std::string> shorter{"loading.final_shear_strain=0.02", "output.cs_window_start=0.01",
                                         "output.cs_window_end=0.02", "output.figures=false", "output.vtk=false"};
  Loaded whole = quick("resume_whole", shorter);
  (void)run_biaxial(whole.config, whole.options);
  Loaded parts = quick("resume_parts", shorter);
  parts.options.stop_at_eps_s = 0.008;
  const BiaxialSummary first = run_biaxial(parts.config, parts.options);
  ASSERT_TRUE(first.stopped_early);
  EXPECT_FALSE(fs::exists(parts.options.out_dir / "history.csv"));
  parts.options.stop_at_eps_s = -1;
  parts.options.resume = true;
  (void)run_biaxial(parts.config, parts.options);
  // Same thread count, same steps: the histories agree to the last bit (the CSV has 10 digits,
  // so compare the text).
  EXPECT_EQ(read_file(whole.options.out_dir / "history.csv"), read_file(parts.options.out_dir / "history.csv"));
  EXPECT_EQ(read_file(whole.options.out_dir / "frames/states.csv"), read_file(parts.options.out_dir / "frames/states.csv"));

  // Resuming the finished run again is an error that names the folder and leaves it as it was
  // (it used to append a copy of the last row to history.csv before failing).
  const std::string history = read_file(parts.options.out_dir / "history.csv");
  try {
    (void)run_biaxial(parts.config, parts.options);
    ADD_FAILURE() << "resumed a finished run";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("complete"), std::string::npos) << e.what();
  }
  EXPECT_EQ(history, read_file(parts.options.out_dir / "history.csv"));
}

}  // namespace
}  // namespace biax::biaxial
