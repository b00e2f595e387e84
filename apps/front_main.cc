// dul-lite: the commands that need no tensors (plugins, config, data check, weights inspect and
// diff, the help), built from the same sources as dul-torch but without LibTorch. The router
// `dul` (apps/router_main.cc) sends those command lines here and every other to dul-torch.
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "apps/cli_main.h"

namespace {

// The command table with a setup for each command whose `lite` column is not empty; empty
// (a mismatch between the table and this list, a bug) when one lacks its setup or has one it
// should not.
std::vector<dul::apps::Command> front_commands() {
  const std::map<std::string, dul::apps::Setup> here = {{"plugins", dul::apps::setup_plugins},
                                                        {"config", dul::apps::setup_config},
                                                        {"data", dul::apps::setup_data},
                                                        {"weights", dul::apps::setup_weights_files}};
  std::vector<dul::apps::Command> out = dul::apps::command_table();
  size_t found = 0;
  for (auto& c : out) {
    const auto it = here.find(c.name);
    if ((it != here.end()) != (*c.lite != '\0')) return {};
    if (it != here.end()) c.setup = it->second, ++found;
  }
  return found == here.size() ? out : std::vector<dul::apps::Command>{};
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<dul::apps::Command> commands = front_commands();
  if (commands.empty()) {
    std::fprintf(stderr, "dul-lite: apps/front_main.cc and the `lite` column of apps/command_table.cc disagree\n");
    return 70;
  }
  dul::apps::CliHooks hooks;
  hooks.require_factories = false;  // the factories are dul-torch's
  return dul::apps::run_cli(argc, argv, commands, hooks);
}
