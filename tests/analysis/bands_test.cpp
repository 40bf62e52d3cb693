// Two states from a table (state file or trajectories), and `biax bands` end to end: a shear layer
// imposed between two frames of a state file is found, with its rotations; bad input is one line.
#include <sys/wait.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "biax/analysis/state_pairs.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/common/particle_state.h"
#include "../cli_run.h"
#include "../temp_dir.h"

namespace biax::analysis {
namespace {
namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = biax::testing::temp_path("bands_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Frame 3 and frame 8 of a 30 x 30 packing (spacing 6 mm): between them a horizontal layer of
// 24 mm shears by gamma = 0.3 and its particles turn by -20 degrees; the rest moves rigidly.
std::vector<ParticleState> sheared_states() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.0005, 0.0005);
  std::vector<ParticleState> s;
  const double a = 0.006, y0 = 0.078, h = 0.024, gamma = 0.3;
  for (int j = 0; j < 30; ++j)
    for (int i = 0; i < 30; ++i) {
      ParticleState p;
      p.particle = j * 30 + i;
      p.x = a * (i + 0.5 * (j % 2)) + u(rng), p.y = a * j * std::sqrt(3.0) / 2 + u(rng);
      p.angle = 3.0;  // rad; the increment below crosses +pi, which the wrap must undo
      p.corners = 6, p.inscribed_radius = 0.0028, p.size = 0;
      p.frame = 3;
      s.push_back(p);
      const double layer = std::clamp(p.y - (y0 - h / 2), 0.0, h);
      p.frame = 8;
      p.x += gamma * layer;
      if (std::abs(p.y - y0) < h / 2) p.angle = 3.0 + 20 * M_PI / 180;
      s.push_back(p);
    }
  return s;
}

TEST(StatePairs, StateFilePairsByIdAndWrapsTheAngle) {
  const fs::path dir = scratch("pairs");
  auto states = sheared_states();
  states.pop_back();  // the last particle is missing in frame 8
  write_particle_states(dir / "states.csv", states);
  const CsvTable t = read_csv(dir / "states.csv");
  EXPECT_EQ(table_frames(t), (std::vector<long long>{3, 8}));
  const MatchedStates m = match_states(t, 3, 8);
  EXPECT_EQ(m.kind, "particle state file");
  EXPECT_EQ(m.unit, "m");
  EXPECT_TRUE(m.y_up);
  EXPECT_EQ(m.ids.size(), 899u);
  EXPECT_EQ(m.only_in_one, 1);
  ASSERT_TRUE(m.has_rotation);
  int turned = 0;
  for (double r : m.rotation_deg) {
    EXPECT_TRUE(std::abs(r) < 1e-9 || std::abs(r - 20) < 1e-9) << r;  // not 20 - 360
    turned += std::abs(r - 20) < 1e-9;
  }
  EXPECT_GT(turned, 100);
  EXPECT_NEAR(m.radius[0], 0.0028, 1e-12);
  try {
    (void)match_states(t, 3, 5);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 5"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(StatePairs, TrajectoriesUseCumulativeTheta) {
  const CsvTable t = parse_csv(
      "frame,particle,x,y,r,theta\n0,1,10,10,5,0\n0,2,30,10,5,0\n0,3,20,30,5,0\n"
      "4,1,11,10,5,400\n4,2,31,10,5,-3\n4,3,21,30,5,1\n",
      "trajectories.csv");
  const MatchedStates m = match_states(t, 0, 4);
  EXPECT_EQ(m.kind, "trajectory table");
  EXPECT_EQ(m.unit, "px");
  EXPECT_FALSE(m.y_up);
  EXPECT_EQ(m.rotation_deg, (std::vector<double>{400, -3, 1}));  // cumulative: no wrap
}

TEST(StatePairs, FrameNearestAStrain) {
  const CsvTable loads = parse_csv("frame,eps_s\n0,0\n1,0.1\n2,0.2\n3,0.25\n4,0.3\n", "loads.csv");
  EXPECT_EQ(frame_nearest_strain(loads, {0, 1, 2, 3, 4}, 0.24), 3);
  EXPECT_EQ(frame_nearest_strain(loads, {0, 2, 4}, 0.24), 2);
  EXPECT_THROW(frame_nearest_strain(loads, {7, 8}, 0.24), Error);
}

using biax::testing::RunResult;
using biax::testing::run_biax;

TEST(BandsCli, FindsTheShearLayerAndItsRotations) {
  const fs::path dir = scratch("cli");
  write_particle_states(dir / "states.csv", sheared_states());
  {
    std::ofstream loads(dir / "loads.csv");
    loads << "frame,eps_s\n3,0.24\n8,0.30\n";
  }
  const fs::path out = dir / "out";
  const RunResult r = run_biax("bands " + (dir / "states.csv").string() + " --loads " + (dir / "loads.csv").string() +
                                   " --out " + out.string(),
                               dir);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  for (const char* f : {"bands.csv", "strain_map.png", "summary.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  const CsvTable bands = read_csv(out / "bands.csv");
  ASSERT_EQ(bands.size(), 900u);
  const std::size_t y = bands.column("y"), eps = bands.column("eps_s"), in = bands.column("in_band"), turn = bands.column("rotation_deg");
  const double y0 = 0.078, h = 0.024, a = 0.006;
  for (std::size_t i = 0; i < bands.size(); ++i) {
    const double d = std::abs(bands.number(i, y) - y0);
    if (d > h / 2 + 1.5 * a) {
      EXPECT_EQ(bands.integer(i, in), 0) << "row " << i;  // rigid parts
    }
    if (d < h / 2 - 1.5 * a && bands.number(i, bands.column("x")) > 2 * a && bands.number(i, bands.column("x")) < 27 * a) {
      EXPECT_EQ(bands.integer(i, in), 1) << "row " << i;
      EXPECT_NEAR(bands.number(i, eps), 0.3, 1e-6);
      EXPECT_NEAR(bands.number(i, turn), 20, 1e-9);
    }
  }
  std::ifstream in_json(out / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(in_json);
  EXPECT_EQ(j["frames"]["from"], 3);
  EXPECT_EQ(j["frames"]["to"], 8);
  EXPECT_DOUBLE_EQ(j["frames"]["eps_s_to"].get<double>(), 0.30);
  EXPECT_EQ(j["input"]["kind"], "particle state file");
  // The band turned by 20 degrees, the rest not at all (up to the layer's edge particles).
  EXPECT_GT(j["rotation_deg"]["mean_abs_in_band"].get<double>(), 15.0);
  EXPECT_LT(j["rotation_deg"]["mean_abs_outside"].get<double>(), 2.0);
  EXPECT_TRUE(j.contains("configuration"));
  EXPECT_TRUE(j["run"].contains("biax_version"));
  fs::remove_all(dir);
}

TEST(BandsCli, ContactsInAndOutsideTheBandWhenTheStatesHaveThem) {
  // The same sheared layer, with contact counts: 2 for every particle whose frame-8 row is in the
  // shear layer's core, 4 elsewhere. Z^m = (sum - N1) / (N - N0 - N1) is then exactly 2 and 4 if
  // the band is the core; the particles at the layer's edges are either, so the band's value lies
  // between.
  const fs::path dir = scratch("contacts");
  auto states = sheared_states();
  const double y0 = 0.078, h = 0.024;
  for (auto& s : states) s.contacts = std::abs(s.y - y0) < h / 2 ? 2 : 4;
  write_particle_states(dir / "states.csv", states);
  const fs::path out = dir / "out";
  const RunResult r = run_biax("bands " + (dir / "states.csv").string() + " --out " + out.string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  ASSERT_TRUE(j["contacts"]["known"].get<bool>());
  EXPECT_LT(j["contacts"]["z_m_in_band"].get<double>(), 2.6);
  EXPECT_GE(j["contacts"]["z_m_in_band"].get<double>(), 2.0);
  EXPECT_GT(j["contacts"]["z_m_outside"].get<double>(), 3.8);
  EXPECT_LE(j["contacts"]["z_m_outside"].get<double>(), 4.0);
  // Without the column: not known, nothing made up.
  write_particle_states(dir / "plain.csv", sheared_states());
  ASSERT_EQ(run_biax("bands " + (dir / "plain.csv").string() + " --out " + (dir / "out2").string(), dir).exit_code, 0);
  const nlohmann::json k = nlohmann::json::parse(std::ifstream(dir / "out2" / "summary.json"));
  EXPECT_FALSE(k["contacts"]["known"].get<bool>());
  EXPECT_TRUE(k["contacts"]["z_m_in_band"].is_null());
  fs::remove_all(dir);
}

TEST(BandsCli, BadInputIsOneLineAndWritesNothing) {
  const fs::path dir = scratch("bad");
  write_particle_states(dir / "states.csv", sheared_states());
  const fs::path out = dir / "out";
  auto expect_failure = [&](const std::string& args, const std::string& needle) {
    biax::testing::expect_one_line_error(run_biax("bands " + args + " --out " + out.string(), dir), needle);
    EXPECT_FALSE(fs::exists(out)) << args;
  };
  expect_failure((dir / "states.csv").string() + " --from 3 --to 5", "frame 5");
  expect_failure((dir / "states.csv").string() + " --from 3", "--from and --to");
  expect_failure((dir / "states.csv").string() + " --from-eps-s 0.2", "--loads");
  expect_failure((dir / "states.csv").string() + " --threshold -1", "bands.threshold");
  {
    std::ofstream f(dir / "no_particle.csv");
    f << "frame,x,y\n0,1,1\n1,1,1\n";
  }
  expect_failure((dir / "no_particle.csv").string(), "particle");
  {
    std::ofstream f(dir / "one_frame.csv");
    f << "frame,particle,x,y\n0,1,1,1\n0,2,2,1\n0,3,1,2\n";
  }
  expect_failure((dir / "one_frame.csv").string(), "two different frames");
  // A load log without a frame column, with frames given: checked before any output.
  {
    std::ofstream f(dir / "loads_noframe.csv");
    f << "eps_s\n0.1\n0.2\n";
  }
  expect_failure((dir / "states.csv").string() + " --from 3 --to 8 --loads " + (dir / "loads_noframe.csv").string(), "frame");
  {
    std::ofstream f(dir / "inf.csv");
    f << "frame,particle,x,y\n0,1,0,0\n0,2,1,0\n0,3,inf,1\n1,1,0,0\n1,2,1,0\n1,3,0,1\n";
  }
  expect_failure((dir / "inf.csv").string(), "finite");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace biax::analysis
