// The subcommands of the `scenelabel` binary. Each Add*Command registers its options on the app
// and a callback that calls into the core library; main() catches errors.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "scenelabel/recon/scene_frames.h"
#include "scenelabel/util/error.h"

namespace scenelabel::cli {

void AddImportCommand(CLI::App& app);
void AddCheckCommand(CLI::App& app);
void AddSynthCommand(CLI::App& app);
void AddIntegrateCommand(CLI::App& app);
void AddEvalCommand(CLI::App& app);
void AddLabelCommand(CLI::App& app);
void AddExportCommand(CLI::App& app);
void AddPreviewCommand(CLI::App& app);
void AddStudioCommand(CLI::App& app);
void AddFitCommand(CLI::App& app);
void AddProposeCommand(CLI::App& app);
void AddBatchCommand(CLI::App& app);
// Every subcommand above, in the order --help lists them.
void AddAllCommands(CLI::App& app);

// "0-99,150,200-210" -> frame indices; throws InputError naming `option` when malformed.
std::vector<int> ParseFrameList(const std::string& text, const std::string& option);

// --edge-filter auto|on|off (EdgeFilter, scene_frames.h), for the commands that fuse depth.
void AddEdgeFilterOption(CLI::App* cmd, EdgeFilter* filter);

// The command-line flag of each field of a core options struct, for one command.
using FlagNames = std::vector<std::pair<std::string, std::string>>;  // (field, flag)

// The InputError the user sees for an OptionError: the field named by its flag (or by the field
// itself when the command has no flag for it).
InputError AsFlagError(const OptionError& e, const FlagNames& flags);

// Runs `run` (a core call), naming the field of any OptionError it throws by its flag.
template <class Run>
auto WithFlagNames(const FlagNames& flags, Run&& run) {
  try {
    return run();
  } catch (const OptionError& e) {
    throw AsFlagError(e, flags);
  }
}

// Runs options.Validate(), naming what is out of range by its flag.
template <class Options>
void ValidateOptions(const Options& options, const FlagNames& flags) {
  WithFlagNames(flags, [&] { options.Validate(); });
}

}  // namespace scenelabel::cli
