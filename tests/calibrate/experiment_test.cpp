#include "biax/calibrate/experiment.h"

#include <gtest/gtest.h>

#include "../temp_dir.h"

#include <cmath>
#include <filesystem>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"

namespace biax::calibrate {
namespace {

namespace fs = std::filesystem;

const char* kMeta =
    "[experiment]\nname = \"circles-39\"\nshape = \"disk\"\nsigma3 = 39.2e3\nbox_width = 0.35\nbox_height = 0.35\n"
    "rod_length = 0.05\n";

fs::path make_folder(const std::string& name, const std::string& meta, const std::string& loads, const std::string& rotation) {
  const fs::path dir = biax::testing::temp_path("experiment_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  if (!meta.empty()) write_file_atomic(dir / "meta.toml", meta);
  if (!loads.empty()) write_file_atomic(dir / "loads.csv", loads);
  if (!rotation.empty()) write_file_atomic(dir / "rotation.csv", rotation);
  return dir;
}

std::string message_of(const fs::path& dir) {
  try {
    (void)load_experiment(dir);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Experiment, LoadsStrainsAndStresses) {
  const auto dir = make_folder("strains", kMeta,
                               "frame,eps_1,eps_3,sigma_1,sigma_3\n0,0,0,39200,39200\n1,0.01,-0.005,60000,39200\n"
                               "2,0.02,-0.012,70000,39200\n",
                               "frame,r_m\n0,0\n1,0.5\n2,1.25\n");
  const Experiment e = load_experiment(dir);
  ASSERT_EQ(e.curves.eps_s.size(), 3u);
  EXPECT_NEAR(e.curves.eps_s[1], 0.015, 1e-12);       // eps_1 - eps_3
  EXPECT_NEAR(e.curves.eps_v[2], 0.008, 1e-12);       // eps_1 + eps_3
  EXPECT_NEAR(e.curves.q_over_p[1], (60000 - 39200) / (0.5 * (60000 + 39200)), 1e-12);
  EXPECT_DOUBLE_EQ(e.curves.r_m_deg[2], 1.25);
  EXPECT_EQ(e.meta.name, "circles-39");
}

TEST(Experiment, DerivesStrainsAndStressesFromWalls) {
  // Top wall moved 3.5 mm down (1 %), right wall 0.35 mm out (-0.1 %); forces on 50 mm rods.
  const double top_force = 60000 * 0.35 * (1 + 0.001) * 0.05;
  const double right_force = 39200 * 0.35 * (1 - 0.01) * 0.05;
  const std::string loads = "frame,top_displacement,right_displacement,top_force,right_force\n"
                            "0,0,0," + std::to_string(39200 * 0.35 * 0.05) + "," + std::to_string(39200 * 0.35 * 0.05) +
                            "\n1,0.0035,-0.00035," + std::to_string(top_force) + "," + std::to_string(right_force) + "\n";
  const auto dir = make_folder("walls", kMeta, loads, "frame,r_m\n0,0\n1,0.4\n");
  const Experiment e = load_experiment(dir);
  EXPECT_NEAR(e.curves.eps_s[1], 0.011, 1e-9);
  EXPECT_NEAR(e.sigma_1[1], 60000, 1e-3);
  EXPECT_NEAR(e.sigma_3[1], 39200, 1e-3);
}

TEST(Experiment, BadInputNamesFileAndField) {
  const std::string loads = "frame,eps_1,eps_3,sigma_1,sigma_3\n0,0,0,1,1\n1,0.01,0,2,1\n";
  EXPECT_NE(message_of(make_folder("nometa", "", loads, "frame,r_m\n0,0\n1,1\n")).find("meta.toml"), std::string::npos);
  EXPECT_NE(message_of(make_folder("norot", kMeta, loads, "")).find("rotation.csv: expected the rotations"), std::string::npos);
  EXPECT_NE(message_of(make_folder("nostress", kMeta, "frame,eps_1,eps_3\n0,0,0\n1,0.01,0\n", "frame,r_m\n0,0\n1,1\n"))
                .find("expected stress columns"),
            std::string::npos);
  EXPECT_NE(message_of(make_folder("frames", kMeta, loads, "frame,r_m\n0,0\n")).find("expected a row for frame 1"),
            std::string::npos);
  EXPECT_NE(message_of(make_folder("rmcol", kMeta, loads, "frame,rm\n0,0\n1,1\n")).find("column 'r_m'"), std::string::npos);
  EXPECT_NE(message_of(make_folder("badmeta", "[experiment]\nsigma3 = -1\n", loads, "frame,r_m\n0,0\n1,1\n"))
                .find("key 'experiment.sigma3'"),
            std::string::npos);
  EXPECT_NE(message_of(make_folder("poly", "[experiment]\nsigma3 = 1e3\nshape = \"polygon\"\n", loads, "frame,r_m\n0,0\n1,1\n"))
                .find("experiment.corners"),
            std::string::npos);
}

}  // namespace
}  // namespace biax::calibrate
