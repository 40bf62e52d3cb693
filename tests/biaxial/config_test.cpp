#include "biax/biaxial/config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/biaxial/history.h"
#include "../temp_dir.h"

namespace biax::biaxial {
namespace {

std::string error_of(const std::string& toml, const std::vector<std::string>& overrides = {}) {
  const biax::testing::TempDir dir("biaxial_config_test");
  const auto path = dir / "config.toml";
  write_file_atomic(path, toml);
  try {
    (void)load_biaxial_config(path.string(), overrides);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(BiaxialConfig, SpecBoxHoldsAbout2700DisksOr2400Hexagons) {
  BiaxialConfig disks;
  const auto [small_d, big_d] = particle_counts(disks);
  // docs/physics.md: about 2700 circular rods; 2:3 by mass.
  EXPECT_NEAR(static_cast<double>(small_d + big_d), 2700, 100);
  const double big_mass = big_d * cross_section_area(disks, disks.big_diameter);
  const double small_mass = small_d * cross_section_area(disks, disks.small_diameter);
  EXPECT_NEAR(big_mass / (big_mass + small_mass), 0.4, 0.005);
  BiaxialConfig hexagons;
  hexagons.shape = "polygon";
  hexagons.corners = 6;
  const auto [small_h, big_h] = particle_counts(hexagons);
  EXPECT_NEAR(static_cast<double>(small_h + big_h), 2400, 100);  // docs/physics.md: about 2400 hexagonal rods
  // A hexagon of inscribed radius r has area 2 sqrt(3) r^2.
  EXPECT_NEAR(cross_section_area(hexagons, 0.01), 2 * std::sqrt(3.0) * 25e-6, 1e-12);
}

TEST(BiaxialConfig, ParticleCountScalesTheBox) {
  BiaxialConfig c;
  c.particle_count = 300;
  const auto [small, big] = particle_counts(c);
  EXPECT_EQ(small + big, 300);
  const auto [w, h] = sample_box(c);
  const double solids = small * cross_section_area(c, c.small_diameter) + big * cross_section_area(c, c.big_diameter);
  EXPECT_NEAR(w * h / solids - 1, c.target_void_ratio, 1e-9);
  EXPECT_NEAR(w / h, 1.0, 1e-12);
}

TEST(BiaxialConfig, BadConfigsNameTheKey) {
  EXPECT_NE(error_of("[loading]\nsigma = 1\n").find("key 'loading.sigma': unknown"), std::string::npos);
  EXPECT_NE(error_of("[loading]\nsigma3 = \"high\"\n").find("key 'loading.sigma3': expected a number"), std::string::npos);
  EXPECT_NE(error_of("[loading]\nsigma3 = -39.2e3\n").find("key 'loading.sigma3': expected a value > 0"), std::string::npos);
  EXPECT_NE(error_of("[sample]\nshape = \"polygon\"\ncorners = 2\n").find("key 'sample.corners'"), std::string::npos);
  EXPECT_NE(error_of("[sample]\nbig_mass_fraction = 1.5\n").find("key 'sample.big_mass_fraction'"), std::string::npos);
  EXPECT_NE(error_of("[sample]\nbig_mass_fraction = 0\n").find("key 'sample.big_mass_fraction'"), std::string::npos);
  EXPECT_NE(error_of("", {"sample.small_diameter=0.02"}).find("sample.small_diameter"), std::string::npos);
  EXPECT_NE(error_of("", {"sample.shape=cube"}).find("expected one of disk, polygon"), std::string::npos);
  EXPECT_EQ(error_of("[loading]\nsigma3 = 19.6e3\n", {"sample.shape=polygon", "sample.corners=5"}), "");
}

TEST(BiaxialHistory, CriticalStateWindowAndInterpolation) {
  std::vector<HistoryRow> rows;
  for (int i = 0; i <= 300; ++i) {
    HistoryRow r;
    r.eps_s = i * 0.001;
    r.q_over_p = r.eps_s < 0.2 ? 0.3 : 0.5;
    r.r_m = 100 * r.eps_s;
    rows.push_back(r);
  }
  const auto cs = critical_state(rows, 0.2, 0.3);
  EXPECT_EQ(cs.points, 101);
  EXPECT_NEAR(cs.q_over_p, 0.5, 1e-12);
  EXPECT_NEAR(history_at(rows, 0.075, &HistoryRow::r_m), 7.5, 1e-9);
  EXPECT_TRUE(std::isnan(history_at(rows, 0.31, &HistoryRow::r_m)));
  // A test that stopped at 10 %: the last quarter of what it reached.
  rows.resize(101);
  const auto early = critical_state(rows, 0.2, 0.3);
  EXPECT_NEAR(early.window_start, 0.075, 1e-12);
  EXPECT_NEAR(early.window_end, 0.1, 1e-12);
}

TEST(BiaxialHistory, CsvRoundTrip) {
  std::vector<HistoryRow> rows(3);
  for (int i = 0; i < 3; ++i) {
    rows[i].step = 1000 * i;
    rows[i].eps_s = 0.001 * i;
    rows[i].q_over_p = 0.1 * i;
    rows[i].lw_sigma_xy = -12.5 * i;
  }
  const biax::testing::TempDir dir("history_test");
  const auto path = dir / "history.csv";
  write_history(path, rows);
  const auto back = read_history(path);
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[2].step, 2000);
  EXPECT_DOUBLE_EQ(back[2].q_over_p, 0.2);
  EXPECT_DOUBLE_EQ(back[2].lw_sigma_xy, -25.0);
}

}  // namespace
}  // namespace biax::biaxial

namespace biax::biaxial {
namespace {

TEST(BiaxialConfig, EveryShippedExampleLoads) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(BIAX_SOURCE_DIR) + "/examples")) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("biaxial_", 0) != 0 || entry.path().extension() != ".toml") continue;
    EXPECT_NO_THROW((void)load_biaxial_config(entry.path().string(), {})) << name;
    ++count;
  }
  EXPECT_GE(count, 10);  // circle, hexagon, quick and the seven polygons of the study
}

}  // namespace
}  // namespace biax::biaxial
