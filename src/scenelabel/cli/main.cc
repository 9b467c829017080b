// scenelabel: turns handheld RGB-D scans into labelled datasets. See README.md.
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <exception>

#include "scenelabel/cli/commands.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/log.h"
#include "scenelabel/version.h"

namespace {

int Run(int argc, char** argv) {
  CLI::App app{"scenelabel: turn a handheld RGB-D scan into a labelled training dataset"};
  app.set_version_flag("--version", std::string("scenelabel ") + scenelabel::kVersion);
  app.require_subcommand(1);
  app.fallthrough();  // global flags such as -q may follow the subcommand
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "Print only warnings and errors (no progress)");
  app.parse_complete_callback([&quiet]() {
    scenelabel::SetLogLevel(quiet ? scenelabel::LogLevel::kQuiet : scenelabel::LogLevel::kNormal);
  });
  scenelabel::cli::AddAllCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::RuntimeError& e) {  // a command's own exit status (batch: 3)
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "scenelabel: error: %s (see --help)\n", e.what());
    return 2;
  } catch (const scenelabel::InputError& e) {
    std::fprintf(stderr, "scenelabel: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scenelabel: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // A file size limit (ulimit -f) then fails the write like a full disk does (EFBIG), with the
  // file named, instead of killing the process mid-write.
  std::signal(SIGXFSZ, SIG_IGN);
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {  // setting up the commands failed: a bug, not bad input
    std::fprintf(stderr, "scenelabel: internal error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "scenelabel: internal error\n");
  }
  return 1;
}
