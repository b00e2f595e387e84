// dul-torch: every subcommand, with LibTorch (apps/commands.cc). `dul` (apps/front_main.cc)
// runs the ones that need no tensors itself and hands the others to this executable.
#include <cstdlib>
#include <cstring>
#include <memory>

#include "apps/cli_main.h"
#include "core/log.h"
#include "core/op_shares.h"
#include "core/runtime.h"

int main(int argc, char** argv) {
  using namespace dul;
  apps::CliHooks hooks;
  hooks.prepare = [](int threads) -> std::function<void()> {
    configure_threads(threads);
    // DUL_OP_SHARES=1: where the command's time went, per LibTorch operator, printed at the end.
    const char* v = std::getenv("DUL_OP_SHARES");
    if (!v || std::strcmp(v, "0") == 0) return {};
    auto shares = std::make_shared<OpShares>();
    return [shares] { spdlog::info("self time per LibTorch operator (DUL_OP_SHARES):\n{}", shares->table(25)); };
  };
  return apps::run_cli(argc, argv, apps::commands(), hooks);
}
