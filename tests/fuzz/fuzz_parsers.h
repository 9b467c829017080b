// The parsers of user files that are fuzzed (`make fuzz`), by name: each reads one file through
// the same function the toolkit uses. A parser may reject its input only with InputError; any
// other exception, a crash or a sanitizer report is a bug.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace scenelabel::fuzz {

struct FuzzParser {
  std::string name;       // also the fuzz target's suffix: fuzz_<name>
  std::string file_name;  // the name the input is written under (some readers look at it)
  void (*parse)(const std::filesystem::path& path);
};

const std::vector<FuzzParser>& FuzzParsers();
const FuzzParser& FindFuzzParser(const std::string& name);

// Parses `path` with `parser`; InputError is the expected rejection and is swallowed.
void ParseOrReject(const FuzzParser& parser, const std::filesystem::path& path);

}  // namespace scenelabel::fuzz
