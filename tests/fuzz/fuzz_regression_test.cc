// Every input the fuzzers found a bug with (tests/fuzz/regressions/<parser>/*) and every seed
// (tests/fuzz/seeds/<parser>/*), read again through its parser: only InputError may come out.
#include <gtest/gtest.h>

#include "fuzz/fuzz_parsers.h"
#include "testing/testing.h"

namespace scenelabel::fuzz {
namespace {
namespace fs = std::filesystem;

TEST(FuzzRegressions, EveryKeptInputIsRejectedCleanly) {
  int inputs = 0;
  for (const char* kind : {"regressions", "seeds"}) {
    const fs::path root = testing::SourceDir() / "tests" / "fuzz" / kind;
    for (const FuzzParser& parser : FuzzParsers()) {
      if (!fs::is_directory(root / parser.name)) continue;
      for (const auto& entry : fs::directory_iterator(root / parser.name)) {
        testing::TempDir dir;
        fs::copy_file(entry.path(), dir / parser.file_name);
        SCOPED_TRACE(entry.path().string());
        EXPECT_NO_THROW(ParseOrReject(parser, dir / parser.file_name));
        ++inputs;
      }
    }
  }
  EXPECT_GT(inputs, 10);
}

}  // namespace
}  // namespace scenelabel::fuzz
