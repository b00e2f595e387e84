// dul-torch: every command, with LibTorch (each apps/cmd_*.cc registers its setup). The router
// `dul` (apps/router_main.cc) hands it every command line that dul-lite (apps/lite_main.cc)
// does not run.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "apps/cli_main.h"
#include "core/error.h"
#include "core/runtime/env_switch.h"
#include "core/runtime/log.h"
#include "core/runtime/op_shares.h"
#include "core/runtime/runtime.h"

int main(int argc, char** argv) {
  using namespace dul;
  apps::CliHooks hooks;
  hooks.prepare = [](int threads) -> std::function<void()> {
    configure_threads(threads);
    spdlog::debug("{}", runtime_summary());  // what this process runs on (--log-level debug)
    // DUL_OP_SHARES=1: where the command's time went, per LibTorch operator, printed at the end;
    // DUL_OP_SHARES=shapes: per operator and input shapes.
    const std::string v = env_choice("DUL_OP_SHARES", {"0", "off", "false", "1", "on", "true", "shapes"}, "0",
                                     "0, off or false (off), 1, on or true (per operator), or shapes");
    const bool shapes = v == "shapes";
    if (!shapes && v != "1" && v != "on" && v != "true") return {};
    auto shares = std::make_shared<OpShares>(shapes ? OpShares::By::Shape : OpShares::By::Name);
    return [shares] { spdlog::info("self time per LibTorch operator (DUL_OP_SHARES):\n{}", shares->table(25)); };
  };
  std::vector<apps::Command> commands;
  try {
    commands = apps::linked_commands(/*lite=*/false);
  } catch (const Error& e) {  // a declaration and its setups disagree: a bug of the build
    std::fprintf(stderr, "dul-torch: %s\n", e.what());
    return 1;
  }
  return apps::run_cli(argc, argv, commands, hooks);
}
