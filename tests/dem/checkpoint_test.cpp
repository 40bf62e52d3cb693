// Checkpoint/resume equality, instability diagnostics, VTK and state-file output.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/common/particle_state.h"
#include "biax/dem/checkpoint.h"
#include "biax/dem/measure.h"
#include "biax/dem/state_file.h"
#include "biax/dem/timestep.h"
#include "biax/dem/vtk.h"
#include "test_worlds.h"
#include "../temp_dir.h"

using namespace biax::dem;
using namespace biax::dem::testing;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path dir = biax::testing::temp_path("dem_test");
  fs::create_directories(dir);
  return dir / name;
}

World sheared_mixture(int threads) {
  WorldSetup s = grid_in_box(make_regular_polygon(6, 0.005), make_disk(0.003), 10, 10, 9);
  s.options.threads = threads;
  World w = make_world(s);
  servo_box(w, 40e3, 0.2, 3000);
  w.walls[kTop].mode = WallMode::Velocity;  // shear: top wall down at constant speed
  w.walls[kTop].velocity = 0.1;  // fast enough to force neighbour rebuilds within the test
  return w;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

}  // namespace

TEST(Checkpoint, ResumedRunIsBitIdenticalToAnUninterruptedOne) {
  // 2N steps straight vs N steps, save, load into a new world, N steps. Neighbour rebuilds,
  // servo and velocity walls and shear history all cross the checkpoint.
  for (int threads : {1, 2}) {
    World straight = sheared_mixture(threads);
    World first = straight;
    const long long n = 500;
    ASSERT_EQ(step(straight, 2 * n).status, StepStatus::Ok);
    ASSERT_EQ(step(first, n).status, StepStatus::Ok);
    const fs::path path = scratch("resume.ckpt");
    save_checkpoint(first, path);
    World resumed = load_checkpoint(path);
    ASSERT_EQ(step(resumed, n).status, StepStatus::Ok);
    EXPECT_TRUE(same_bits(straight.x, resumed.x)) << threads;
    EXPECT_TRUE(same_bits(straight.y, resumed.y));
    EXPECT_TRUE(same_bits(straight.angle, resumed.angle));
    EXPECT_TRUE(same_bits(straight.omega, resumed.omega));
    EXPECT_TRUE(same_bits(straight.pairs.shear, resumed.pairs.shear));
    EXPECT_EQ(std::memcmp(&straight.walls[kRight].origin, &resumed.walls[kRight].origin, sizeof(Vec2)), 0);
    EXPECT_EQ(straight.step, resumed.step);
    EXPECT_GT(straight.neighbours.builds, first.neighbours.builds);  // rebuilds after the checkpoint
  }
}

TEST(Checkpoint, ResultsDoNotDependOnTheThreadCount) {
  // The force reduction is a gather in a fixed order, so 1 and 2 threads agree to the bit.
  World a = sheared_mixture(1), b = sheared_mixture(2);
  const StepSummary sa = step(a, 300), sb = step(b, 300);
  EXPECT_TRUE(same_bits(a.x, b.x));
  EXPECT_EQ(std::memcmp(&sa.kinetic_energy, &sb.kinetic_energy, sizeof(double)), 0);  // summed in fixed chunks
  EXPECT_TRUE(same_bits(a.omega, b.omega));
}

TEST(Checkpoint, DamagedFilesAreRefused) {
  World w = sheared_mixture(1);
  const fs::path path = scratch("damaged.ckpt");
  save_checkpoint(w, path);
  std::string bytes = biax::read_file(path);
  bytes[bytes.size() / 2] ^= 0x5a;
  biax::write_file_atomic(path, bytes, true);
  try {
    load_checkpoint(path);
    FAIL();
  } catch (const biax::Error& e) {
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos);
  }
  biax::write_file_atomic(path, "not a checkpoint", true);
  EXPECT_THROW(load_checkpoint(path), biax::Error);
  EXPECT_THROW(load_checkpoint(scratch("missing.ckpt")), biax::Error);
}

TEST(Instability, TooLargeAForcedTimeStepStopsWithADiagnosticAndKeepsTheLastGoodCheckpoint) {
  World w = sheared_mixture(1);
  const fs::path path = scratch("good.ckpt");
  StepSummary ok = step_with_checkpoints(w, 400, path, 200);
  ASSERT_EQ(ok.status, StepStatus::Ok);
  const long long good_step = w.step;
  set_time_step(w, 8 * w.dt_stable, true);  // forced far beyond the stable step
  const StepSummary bad = step_with_checkpoints(w, 5000, path, 200);
  EXPECT_EQ(bad.status, StepStatus::Unstable);
  EXPECT_NE(bad.diagnostic.find("step"), std::string::npos) << bad.diagnostic;
  EXPECT_LT(bad.steps, 5000);
  const World kept = load_checkpoint(path);
  EXPECT_EQ(kept.step, good_step + (bad.steps / 200) * 200);  // only stable intervals were saved
  for (double v : kept.vx) EXPECT_TRUE(std::isfinite(v));
}

TEST(Output, VtkAndStateFilesDescribeTheParticles) {
  World w = sheared_mixture(1);
  step(w, 10);
  const fs::path particles = scratch("p.vtp"), contacts = scratch("c.vtp"), states = scratch("s.csv");
  write_vtk_particles(w, particles, 24);
  write_vtk_contacts(w, contacts);
  const std::string text = biax::read_file(particles);
  // 100 cells; hexagons have 6 points, disks 24.
  std::size_t hexagons = 0;
  for (int s : w.shape_index) hexagons += s == 0;
  const std::size_t points = 6 * hexagons + 24 * (w.size() - hexagons);
  EXPECT_NE(text.find("NumberOfPoints=\"" + std::to_string(points) + "\" NumberOfPolys=\"100\""), std::string::npos);
  for (const char* name : {"\"id\"", "size_class", "velocity", "angular_velocity", "rotation", "contact_count"})
    EXPECT_NE(text.find(name), std::string::npos) << name;
  const std::string ctext = biax::read_file(contacts);
  EXPECT_NE(ctext.find("normal_force"), std::string::npos);
  EXPECT_NE(ctext.find("shear_force"), std::string::npos);
  const Vec2 origin{w.walls[kLeft].origin.x, w.walls[kBottom].origin.y};
  biax::write_particle_states(states, particle_states(w, 7, origin));
  const auto back = biax::read_particle_states(states);
  ASSERT_EQ(back.size(), w.size());
  for (std::size_t i = 0; i < w.size(); ++i) {
    EXPECT_EQ(back[i].frame, 7);
    EXPECT_NEAR(back[i].x, w.x[i] - origin.x, 1e-12);
    EXPECT_NEAR(back[i].angle, w.angle[i], 1e-10);
    EXPECT_EQ(back[i].corners, w.shape_index[i] == 0 ? 6 : 0);
    EXPECT_EQ(back[i].size, w.size_class[i]);
  }
}
