// Inputs the fuzz targets (fuzz/) found, kept as tests: each was a crash or sanitizer report.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "biax/tracking/feature_io.h"
#include "../temp_dir.h"

// Found reviewing what fuzz/state_fuzz.cpp reaches (UBSan: "1e+10 is outside the range of
// representable values of type 'int'"):
// read_features_csv cast a finite size of any magnitude to int. Beyond int it is "not classified"
// (-1), as nan is; sizes within int are kept as before.
TEST(FuzzRegression, AFeatureSizeBeyondIntIsNotClassified) {
  const std::filesystem::path path =
      (biax::testing::temp_path("features_fuzz") += ".csv");
  std::ofstream(path) << "frame,x,y,r,size\n0,1,2,3,1e10\n0,4,5,3,-1e300\n0,6,7,3,1\n";
  const auto features = biax::tracking::read_features_csv(path);
  std::filesystem::remove(path);
  ASSERT_EQ(features.size(), 3u);
  EXPECT_EQ(features[0].size, -1);
  EXPECT_EQ(features[1].size, -1);
  EXPECT_EQ(features[2].size, 1);
}
