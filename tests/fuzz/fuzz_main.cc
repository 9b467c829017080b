// libFuzzer entry point for one parser (SCENELABEL_FUZZ_PARSER names it, fuzz_parsers.h): each
// input is written to a file in a private temporary folder and read back through the parser.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "fuzz/fuzz_parsers.h"

namespace {

const std::filesystem::path& InputPath() {
  static const std::filesystem::path path = [] {
    const char* tmp = std::getenv("TMPDIR");
    const std::filesystem::path dir = std::filesystem::path(tmp ? tmp : "/tmp") /
                                      ("scenelabel-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    return dir / scenelabel::fuzz::FindFuzzParser(SCENELABEL_FUZZ_PARSER).file_name;
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path& path = InputPath();
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  if (size > 0) std::fwrite(data, 1, size, f);
  std::fclose(f);
  scenelabel::fuzz::ParseOrReject(scenelabel::fuzz::FindFuzzParser(SCENELABEL_FUZZ_PARSER), path);
  return 0;
}
