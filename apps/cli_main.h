// The command-line driver both executables share: global options, one subcommand, errors to
// exit codes (0 ok, 1 failure, 2 usage).
#pragma once

#include <functional>
#include <vector>

#include "apps/command.h"

namespace dul::apps {

struct CliHooks {
  // After parsing, before the command runs (threads: --threads); returns what runs after it.
  std::function<std::function<void()>(int threads)> prepare;
  bool require_factories = true;  // verify_registries(): every declared plugin has a factory
};

int run_cli(int argc, char** argv, const std::vector<Command>& commands, const CliHooks& hooks);

}  // namespace dul::apps
