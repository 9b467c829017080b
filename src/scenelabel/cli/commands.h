// The subcommands of the `scenelabel` binary. Each Add*Command registers its options on the app
// and a callback that calls into the core library; main() catches errors.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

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

// "0-99,150,200-210" -> frame indices; throws InputError naming `option` when malformed.
std::vector<int> ParseFrameList(const std::string& text, const std::string& option);

}  // namespace scenelabel::cli
