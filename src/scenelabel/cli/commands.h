// The subcommands of the `scenelabel` binary. Each Add*Command registers its options on the app
// and a callback that calls into the core library; main() catches errors.
#pragma once

#include <CLI/CLI.hpp>

namespace scenelabel::cli {

void AddImportCommand(CLI::App& app);
void AddCheckCommand(CLI::App& app);
void AddSynthCommand(CLI::App& app);
void AddIntegrateCommand(CLI::App& app);
void AddEvalCommand(CLI::App& app);

}  // namespace scenelabel::cli
