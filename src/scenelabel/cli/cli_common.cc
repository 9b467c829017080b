#include <algorithm>
#include <string>

#include "scenelabel/cli/commands.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"

namespace scenelabel::cli {
namespace fs = std::filesystem;

std::vector<int> ParseFrameList(const std::string& text, const std::string& option) {
  std::vector<int> frames;
  for (const std::string& part : SplitFields(text, ',')) {
    const std::string item(Trim(part));
    const size_t dash = item.find('-', 1);
    const std::optional<long long> first = ParseInt(item.substr(0, dash));
    const std::optional<long long> last =
        dash == std::string::npos ? first : ParseInt(item.substr(dash + 1));
    if (!first || !last || *first < 0 || *last < *first || *last - *first > 10000000) {
      throw InputError(option, "",
                       "expected frame numbers and ranges like 0-99,150, got '" + item + "'");
    }
    for (long long f = *first; f <= *last; ++f) frames.push_back(static_cast<int>(f));
  }
  if (frames.empty()) throw InputError(option, "", "expected at least one frame");
  return frames;
}

void AddAllCommands(CLI::App& app) {
  AddImportCommand(app);
  AddCheckCommand(app);
  AddSynthCommand(app);
  AddIntegrateCommand(app);
  AddLabelCommand(app);
  AddExportCommand(app);
  AddPreviewCommand(app);
  AddStudioCommand(app);
  AddFitCommand(app);
  AddProposeCommand(app);
  AddEvalCommand(app);
  AddBatchCommand(app);
}

InputError AsFlagError(const OptionError& e, const FlagNames& flags) {
  for (const auto& [field, flag] : flags)
    if (field == e.field()) return InputError(flag, "", e.message());
  return InputError(e.field(), "", e.message());
}

void AddEdgeFilterOption(CLI::App* cmd, EdgeFilter* filter) {
  cmd->add_option_function<std::string>(
         "--edge-filter", [filter](const std::string& name) { *filter = ParseEdgeFilter(name); },
         "Drop depth pixels on depth discontinuities (flying pixels): auto (where no "
         "high-confidence map already cleared them), on, off")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->default_str(EdgeFilterName(*filter));
}

}  // namespace scenelabel::cli
