#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;

TEST(Text, SplitsAndTrimsFields) {
  EXPECT_EQ(SplitFields("1.0, 2.0 ,3", ','), (std::vector<std::string>{"1.0", "2.0", "3"}));
  EXPECT_EQ(SplitFields("a,,b", ','), (std::vector<std::string>{"a", "", "b"}));
  EXPECT_EQ(SplitWhitespace("  a\tb \n c "), (std::vector<std::string>{"a", "b", "c"}));
}

TEST(Text, ParsesNumbersExactlyOrNotAtAll) {
  EXPECT_DOUBLE_EQ(*ParseDouble(" 1327.616 "), 1327.616);
  EXPECT_DOUBLE_EQ(*ParseDouble("+2.5e-3"), 2.5e-3);
  EXPECT_FALSE(ParseDouble("1.0abc"));
  EXPECT_FALSE(ParseDouble(""));
  EXPECT_FALSE(ParseDouble("1,5"));
  EXPECT_TRUE(std::isnan(*ParseDouble("nan")));
  EXPECT_EQ(*ParseInt("000012"), 12);
  EXPECT_FALSE(ParseInt("12.5"));
}

TEST(Text, FormatDoubleRoundTrips) {
  for (double x : {0.1, 1.0 / 3.0, -1e-17, 123456789.123, 0.7103584}) {
    EXPECT_EQ(*ParseDouble(FormatDouble(x)), x);
  }
  EXPECT_EQ(FrameStem(42), "000042");
}

TEST(Text, SplitLinesKeepsLineNumbers) {
  EXPECT_EQ(SplitLines("a\r\n\nb"), (std::vector<std::string>{"a", "", "b"}));
}

TEST(Error, InputErrorJoinsPathWhereAndMessage) {
  const InputError e("a/b.csv", "line 3", "expected 9 fields, got 8");
  EXPECT_STREQ(e.what(), "a/b.csv: line 3: expected 9 fields, got 8");
  EXPECT_STREQ(InputError("", "--every", "expected a positive integer").what(),
               "--every: expected a positive integer");
  EXPECT_THROW(SL_CHECK(1 == 2), InternalError);
}

TEST(Error, OptionErrorNamesTheFieldAndNestedFieldsGetTheirPrefix) {
  const OptionError e("voxel_size", "metres in 0.001..0.2");
  EXPECT_STREQ(e.what(), "voxel_size: expected metres in 0.001..0.2");
  EXPECT_EQ(e.field(), "voxel_size");
  try {
    ValidateNested("tsdf", [] { throw OptionError("voxel_size", "metres"); });
    ADD_FAILURE() << "ValidateNested swallowed the error";
  } catch (const OptionError& nested) {
    EXPECT_EQ(nested.field(), "tsdf.voxel_size");
    EXPECT_STREQ(nested.what(), "tsdf.voxel_size: expected metres");
  }
}

TEST(Fs, AtomicWriteKeepsBackup) {
  testing::TempDir dir;
  const fs::path file = dir / "annotations.json";
  WriteFileAtomic(file, "one", true);
  EXPECT_FALSE(fs::exists(dir / "annotations.json.bak"));
  WriteFileAtomic(file, "two", true);
  EXPECT_EQ(ReadTextFile(file), "two");
  EXPECT_EQ(ReadTextFile(dir / "annotations.json.bak"), "one");
  // No temporary files are left behind.
  int count = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir.path())) ++count;
  EXPECT_EQ(count, 2);
}

TEST(Fs, StagedDirLeavesNothingWithoutCommit) {
  testing::TempDir dir;
  {
    StagedDir staged(dir / "scene", false);
    testing::WriteText(staged.path() / "x.txt", "x");
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
  {
    StagedDir staged(dir / "scene", false);
    testing::WriteText(staged.path() / "x.txt", "x");
    staged.Commit();
  }
  EXPECT_TRUE(fs::exists(dir / "scene" / "x.txt"));
  EXPECT_THROW(StagedDir(dir / "scene", false), InputError);
  {
    StagedDir staged(dir / "scene", true);
    testing::WriteText(staged.path() / "y.txt", "y");
    staged.Commit();
  }
  EXPECT_FALSE(fs::exists(dir / "scene" / "x.txt"));
  EXPECT_TRUE(fs::exists(dir / "scene" / "y.txt"));
  // The .bak of an atomic write is a whole file even when kept twice in a row.
  WriteFileAtomic(dir / "scene" / "y.txt", "second", true);
  WriteFileAtomic(dir / "scene" / "y.txt", "third", true);
  EXPECT_EQ(ReadTextFile(dir / "scene" / "y.txt.bak"), "second");
  fs::remove(dir / "scene" / "y.txt.bak");
  int count = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir.path())) ++count;
  EXPECT_EQ(count, 1);
}

TEST(Text, ReadTextFileNamesMissingFile) {
  try {
    ReadTextFile("/nonexistent/x.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "/nonexistent/x.csv");
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos);
  }
}

}  // namespace
}  // namespace scenelabel
