// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
// dul-lite: the commands that need no tensors (plugins, config, data check, weights inspect and
// diff, the help), built from the same sources as dul-torch but without LibTorch
// (cmake/front_end.cmake picks them). The router `dul` (apps/router_main.cc) sends those
// command lines here and every other to dul-torch (apps/torch_main.cc).
#include <cstdio>
#include <vector>

#include "apps/cli_main.h"
#include "core/error.h"

int main(int argc, char** argv) {
  std::vector<dul::apps::Command> commands;
  try {
    commands = dul::apps::linked_commands(/*lite=*/true);
  } catch (const dul::Error& e) {  // a declaration and its setups disagree: a bug of the build
    std::fprintf(stderr, "dul-lite: %s\n", e.what());
    return 1;
  }
  dul::apps::CliHooks hooks;
  hooks.require_factories = false;  // the factories are dul-torch's
  return dul::apps::run_cli(argc, argv, commands, hooks);
}
