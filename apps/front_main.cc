// dul-lite: the commands that need no tensors (plugins, config, data check, weights inspect and
// diff, the help), built from the same sources as dul-torch but without LibTorch. The router
// `dul` (apps/router_main.cc) sends those command lines here and every other to dul-torch.
#include <map>
#include <string>
#include <vector>

#include "apps/cli_main.h"

namespace {

std::vector<dul::apps::Command> front_commands() {
  const std::map<std::string, dul::apps::Setup> here = {{"plugins", dul::apps::setup_plugins},
                                                        {"config", dul::apps::setup_config},
                                                        {"data", dul::apps::setup_data},
                                                        {"weights", dul::apps::setup_weights_files}};
  std::vector<dul::apps::Command> out = dul::apps::command_table();
  for (auto& c : out)
    if (auto it = here.find(c.name); it != here.end()) c.setup = it->second;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  dul::apps::CliHooks hooks;
  hooks.require_factories = false;  // the factories are dul-torch's
  return dul::apps::run_cli(argc, argv, front_commands(), hooks);
}
