// The biaxial test in a periodic cell (sample.boundary = "periodic", docs/physics.md, "The box"),
// on the quick example's packing size: the isotropic state holds the servo's target in the
// cell's own Love-Weber stress, shear holds sigma3 and mobilises strength, resume is
// bit-identical, a cell too small is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <unistd.h>

#include "biax/biaxial/config.h"
#include "biax/biaxial/history.h"
#include "biax/biaxial/protocol.h"
#include "biax/common/atomic_file.h"
#include "biax/common/config.h"
#include "biax/common/error.h"
#include "biax/dem/checkpoint.h"
#include "biax/dem/measure.h"
#include "quick_config.h"

namespace biax::biaxial {
namespace {

namespace fs = std::filesystem;

testing::QuickSetup periodic_quick(const std::string& name, std::vector<std::string> overrides = {}) {
  overrides.insert(overrides.begin(), {"sample.boundary=periodic", "output.vtk=false", "output.figures=false"});
  return testing::quick_setup(name, overrides);
}

TEST(PeriodicRun, StaticPackingHoldsTheServoTargetInItsOwnStress) {
  // Isotropic compression converged to 0.2 % and an unbalanced-force ratio of 1e-4: the cell's
  // Love-Weber stress is the target within 0.5 % on both axes (what is left is the 0.2 %).
  testing::QuickSetup l = periodic_quick("periodic_iso", {"loading.isotropic_tolerance=0.002",
                                                  "loading.unbalanced_force_tolerance=1e-4"});
  l.options.stop_at_eps_s = 0;
  run_biaxial(l.config, l.options);
  const fs::path dir = l.options.out_dir / "checkpoint";
  const auto j = nlohmann::json::parse(read_file(dir / "protocol.json"));
  EXPECT_TRUE(j.at("isotropic_converged").get<bool>());
  dem::World w = dem::load_checkpoint(dir / j.at("world_file").get<std::string>());
  ASSERT_TRUE(w.cell.enabled);
  EXPECT_TRUE(w.walls.empty());
  // The servo's state must be a static one: held still and relaxed to an unbalanced-force ratio
  // of 1e-5, the packing keeps the target stress (a packing still moving would relax away).
  dem::set_cell_rates(w, 0, 0);
  double ratio = 1;
  for (int chunk = 0; chunk < 2000 && ratio >= 1e-5; ++chunk) {
    ASSERT_EQ(dem::step(w, 500).status, dem::StepStatus::Ok);
    ratio = dem::unbalanced_force_ratio(w);
  }
  ASSERT_LT(ratio, 1e-5);
  const dem::Stress2 lw = dem::love_weber_stress(w, w.cell.width * w.cell.height);
  EXPECT_NEAR(lw.xx / 39.2e3, 1, 0.005);
  EXPECT_NEAR(lw.yy / 39.2e3, 1, 0.005);
  EXPECT_NEAR(lw.xy, lw.yx, 0.005 * 39.2e3);
  fs::remove_all(l.options.out_dir);
}

TEST(PeriodicRun, ShearHoldsSigma3AndMobilisesStrength) {
  // With every output the box writes (figures, maps, VTK), drawn in the cell.
  testing::QuickSetup l = periodic_quick("periodic_shear", {"output.vtk=true", "output.figures=true"});
  const BiaxialSummary s = run_biaxial(l.config, l.options);
  const auto rows = read_history(l.options.out_dir / "history.csv");
  ASSERT_GT(rows.size(), 40u);
  for (const HistoryRow& r : rows) {
    for (double v : {r.eps_v, r.sigma_1, r.sigma_3, r.q_over_p, r.r_m, r.z_m}) ASSERT_TRUE(std::isfinite(v));
      // With integral action the lateral servo holds sigma3 to well within 1 % (measured 0.15 %).
    if (r.eps_s > 0.01) {
      EXPECT_NEAR(r.sigma_3 / 39.2e3, 1, 0.01) << r.eps_s;
    }
  }
  EXPECT_TRUE(s.sigma3_held);
  EXPECT_GT(rows.back().q_over_p, 0.3);     // strength mobilised (dense disks, mu 0.2)
  EXPECT_GT(rows.back().r_m, rows[rows.size() / 2].r_m);
  EXPECT_LT(s.max_inertial_number, 1e-3);
  // The axial strain is the imposed one: the top edge moves at rate h0, so eps_1 = rate t (to the
  // rounding of the height summed over ~5000 steps).
  for (const HistoryRow& r : rows) EXPECT_NEAR(r.eps_1, s.axial_strain_rate * r.time, 1e-9) << r.eps_s;
  for (const char* f : {"summary.json", "frames/states.csv", "frames/loads.csv", "figures/rotation_map.png",
                        "figures/force_chains.png", "snapshots/particles_eps_s_005.0.vtp"})
    EXPECT_TRUE(fs::exists(l.options.out_dir / f)) << f;
  fs::remove_all(l.options.out_dir);
}

TEST(PeriodicRun, InterruptedAndResumedRunEqualsUninterrupted) {
  const std::vector<std::string> shorter{"loading.final_shear_strain=0.02", "output.cs_window_start=0.01",
                                         "output.cs_window_end=0.02"};
  testing::QuickSetup whole = periodic_quick("periodic_whole", shorter);
  run_biaxial(whole.config, whole.options);
  testing::QuickSetup parts = periodic_quick("periodic_parts", shorter);
  parts.options.stop_at_eps_s = 0.008;
  ASSERT_TRUE(run_biaxial(parts.config, parts.options).stopped_early);
  parts.options.stop_at_eps_s = -1;
  parts.options.resume = true;
  run_biaxial(parts.config, parts.options);
  EXPECT_EQ(read_file(whole.options.out_dir / "history.csv"), read_file(parts.options.out_dir / "history.csv"));
  EXPECT_EQ(read_file(whole.options.out_dir / "frames/states.csv"), read_file(parts.options.out_dir / "frames/states.csv"));
  fs::remove_all(whole.options.out_dir);
  fs::remove_all(parts.options.out_dir);
}

TEST(PeriodicRun, CellTooSmallIsRefusedWithOneLine) {
  try {
    // 20 rods: the box that holds them at e = 0.2 is ~30 mm, under three 10 mm rods and the skin.
    periodic_quick("periodic_small", {"sample.particle_count=20"});
    FAIL() << "a cell for 20 rods was accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("sample.box_width"), std::string::npos) << m;
    EXPECT_NE(m.find("three big particles"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace biax::biaxial
