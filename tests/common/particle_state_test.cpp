// read_particle_states: the corner count a reader allocates by is bounded (found reviewing what
// the state fuzz target reaches: `biax render --states` drew a polygon of any corner count).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "biax/common/error.h"
#include "biax/common/particle_state.h"
#include "../temp_dir.h"

namespace biax {
namespace {

std::string error_reading(const std::string& corners) {
  const auto path = (biax::testing::temp_path("states") += ".csv");
  std::ofstream(path) << "frame,particle,x,y,angle,corners,inscribed_radius,size\n0,0,0.01,0.01,0," << corners << ",0.005,0\n";
  std::string message;
  try {
    (void)read_particle_states(path);
  } catch (const Error& e) {
    message = e.what();
  }
  std::filesystem::remove(path);
  return message;
}

TEST(ParticleStates, CornerCountsAreBounded) {
  EXPECT_EQ(error_reading("0"), "");   // a disk
  EXPECT_EQ(error_reading("20"), "");  // the study's roundest polygon
  EXPECT_EQ(error_reading("1000"), "");
  for (const char* bad : {"2", "1001", "1000000000", "-5"}) {
    const std::string m = error_reading(bad);
    EXPECT_NE(m.find("column 'corners': expected 0 (disk) or 3 to 1000, got"), std::string::npos) << bad << ": " << m;
  }
}

}  // namespace
}  // namespace biax
