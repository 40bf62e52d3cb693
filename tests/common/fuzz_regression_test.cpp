// Inputs the fuzz targets (fuzz/) found, kept as tests: each was a crash or sanitizer report.
#include <gtest/gtest.h>

#include "biax/common/csv.h"
#include "biax/common/error.h"

// fuzz/csv_fuzz.cpp, UBSan "inf is outside the range of representable values of type 'long
// long'": integer() cast any whole-valued double, inf and 1e300 included.
TEST(FuzzRegression, IntegerCellsOutsideLongLongAreRefused) {
  const biax::CsvTable t = biax::parse_csv("frame\ninf\n-inf\n1e300\n9223372036854775808\n-9007199254740992\n", "t.csv");
  for (std::size_t row = 0; row < 4; ++row) {
    try {
      (void)t.integer(row, 0);
      FAIL() << "row " << row << " accepted";
    } catch (const biax::Error& e) {
      EXPECT_NE(std::string(e.what()).find("t.csv:" + std::to_string(row + 2) + ": column 'frame': expected an integer"),
                std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(t.integer(4, 0), -9007199254740992LL);
}
