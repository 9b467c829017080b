#include <memory>
#include <string>

#include "scenelabel/cli/commands.h"
#include "scenelabel/studio/scene_fit.h"
#include "scenelabel/util/log.h"

namespace scenelabel::cli {

void AddProposeCommand(CLI::App& app) {
  struct Args {
    std::string scene;
    double min_score = 0.15;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "propose",
      "Propose a box for every object on a support, into annotations.json's `proposals`");
  cmd->add_option("scene", args->scene, "An integrated scene folder")->required();
  cmd->add_option("--min-score", args->min_score, "Keep proposals scoring at least this (0..1)")
      ->capture_default_str();
  cmd->callback([args]() {
    const ProposeResult r = WithFlagNames({{"min_score", "--min-score"}}, [&] {
      return ProposeInScene(args->scene, args->min_score);
    });
    LogInfo("propose: " + std::to_string(r.proposals) + " proposals -> " + r.annotations.string());
  });
}

}  // namespace scenelabel::cli
