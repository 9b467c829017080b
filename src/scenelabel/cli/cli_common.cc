#include <algorithm>

#include "scenelabel/cli/commands.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"

namespace scenelabel::cli {
namespace fs = std::filesystem;

std::vector<fs::path> ScenesIn(const fs::path& path) {
  if (!fs::is_directory(path)) throw InputError(path.string(), "", "expected a scene or dataset folder");
  if (fs::exists(path / "frames.csv")) return {path};
  std::vector<fs::path> scenes;
  for (const auto& entry : fs::directory_iterator(path)) {
    if (entry.is_directory() && fs::exists(entry.path() / "frames.csv")) scenes.push_back(entry.path());
  }
  std::sort(scenes.begin(), scenes.end());
  if (scenes.empty())
    throw InputError(path.string(), "", "expected a scene folder (with frames.csv) or a dataset of them");
  return scenes;
}

std::vector<int> ParseFrameList(const std::string& text, const std::string& option) {
  std::vector<int> frames;
  for (const std::string& part : SplitFields(text, ',')) {
    const std::string item(Trim(part));
    const size_t dash = item.find('-', 1);
    const std::optional<long long> first = ParseInt(item.substr(0, dash));
    const std::optional<long long> last =
        dash == std::string::npos ? first : ParseInt(item.substr(dash + 1));
    if (!first || !last || *first < 0 || *last < *first || *last - *first > 10000000) {
      throw InputError(option, "", "expected frame numbers and ranges like 0-99,150, got '" + item + "'");
    }
    for (long long f = *first; f <= *last; ++f) frames.push_back(static_cast<int>(f));
  }
  if (frames.empty()) throw InputError(option, "", "expected at least one frame");
  return frames;
}

}  // namespace scenelabel::cli
