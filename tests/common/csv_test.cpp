#include "biax/common/csv.h"

#include <gtest/gtest.h>

#include "../temp_dir.h"

#include <filesystem>

#include "biax/common/error.h"

namespace {

TEST(Csv, WriteThenReadRoundTrips) {
  const auto dir = biax::testing::temp_path("csv");
  std::filesystem::create_directories(dir);
  const auto path = dir / "t.csv";
  std::filesystem::remove(path);
  {
    biax::CsvWriter w(path, {"frame", "x", "label"});
    w << 3 << 1.25 << "a,b";
    w.end_row();
    w << 4 << -2.5e-7 << "plain";
    w.end_row();
    EXPECT_FALSE(std::filesystem::exists(path));  // nothing visible before commit
    w.commit();
  }
  const biax::CsvTable t = biax::read_csv(path);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t.integer(0, t.column("frame")), 3);
  EXPECT_DOUBLE_EQ(t.number(1, t.column("x")), -2.5e-7);
  EXPECT_EQ(t.rows[0][t.column("label")], "a,b");
}

TEST(Csv, UncommittedWriterLeavesNoFile) {
  const auto path = biax::testing::temp_path("csv_uncommitted") += ".csv";
  std::filesystem::remove(path);
  {
    biax::CsvWriter w(path, {"a"});
    w << 1.0;
    w.end_row();
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  for (const auto& entry : std::filesystem::directory_iterator(path.parent_path()))
    EXPECT_EQ(entry.path().string().find("biax_csv_uncommitted.csv.tmp"), std::string::npos);
}

TEST(Csv, ErrorsNameFileLineAndColumn) {
  const biax::CsvTable t = biax::parse_csv("frame,x\n0,1.5\n1,abc\n", "f.csv");
  try {
    (void)t.numbers("x");
    FAIL();
  } catch (const biax::Error& e) {
    EXPECT_STREQ(e.what(), "f.csv:3: column 'x': expected a number, got 'abc'");
  }
  EXPECT_THROW((void)t.column("y"), biax::Error);
  EXPECT_THROW(biax::parse_csv("a,b\n1\n", "g.csv"), biax::Error);
  EXPECT_THROW(biax::parse_csv("", "h.csv"), biax::Error);
}

}  // namespace

TEST(Csv, AByteOrderMarkIsNotPartOfTheFirstColumn) {
  // Spreadsheets save "UTF-8 CSV" with a BOM; it was once reported as a missing `frame`.
  const biax::CsvTable t = biax::parse_csv("\xEF\xBB\xBF" "frame,x,y\n0,1,2\n", "bom.csv");
  ASSERT_TRUE(t.has_column("frame"));
  EXPECT_EQ(t.integer(0, t.column("frame")), 0);
}

TEST(Csv, ADuplicatedColumnIsRefusedWithItsName) {
  try {
    biax::parse_csv("frame,x,y,x\n0,1,2,3\n", "dup.csv");
    FAIL() << "expected an error";
  } catch (const biax::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("dup.csv:1"), std::string::npos) << m;
    EXPECT_NE(m.find("column 'x'"), std::string::npos) << m;
  }
}
