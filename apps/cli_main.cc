// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "apps/cli_main.h"

#include <algorithm>
#include <filesystem>
#include <memory>
#include <thread>

#include <CLI/CLI.hpp>

#include "apps/global_options.h"
#include "core/error.h"
#include "core/io/image_header.h"
#include "core/registry/plugin_catalog.h"
#include "core/runtime/env_switch.h"
#include "core/runtime/log.h"
#include "core/runtime/progress.h"
#include "core/train/signals.h"

namespace dul::apps {

int run_cli(int argc, char** argv, const std::vector<Command>& commands, const CliHooks& hooks) {
  CLI::App app{"dul: cross-view UAV localization with a visually prompted, text-free diffusion model"};
  app.require_subcommand(1, 1);
  app.footer("Environment variables (DUL_THREADS, DUL_MAX_IMAGE_PIXELS, DUL_LOG_LEVEL, ...): docs/environment.md");
  app.fallthrough();
  int threads = 0;
  std::string log_level = "info";
  // At most 4 a core: more only slows every op down (100000 hang the process).
  const int most_threads = 4 * static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  app.add_option(kThreadsOption, threads, "CPU threads (0: every core)")
      ->capture_default_str()
      ->check(CLI::Range(0, most_threads));
  app.add_option(kLogLevelOption, log_level, "trace, debug, info, warn, error, off")->capture_default_str();

  std::vector<std::pair<CLI::App*, Runner>> runners;
  for (const auto& c : commands) {
    CLI::App* sub = app.add_subcommand(c.info.name, c.info.summary);
    sub->group(c.info.group);
    runners.emplace_back(sub, c.setup ? c.setup(*sub) : Runner{});
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help exits 0; every usage error 2 (CLI11's own codes vary by kind).
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    init_logging(log_level);
    max_image_pixels();  // a bad DUL_MAX_IMAGE_PIXELS fails here, not inside a worker thread
    check_env_switches();
    check_progress_env();
    verify_registries(hooks.require_factories);
    std::function<void()> finish = hooks.prepare ? hooks.prepare(threads) : std::function<void()>{};
    for (auto& [sub, run] : runners)
      if (sub->parsed()) {
        if (!run)
          throw Error("'" + sub->get_name() +
                      "' runs in dul-torch, not in this executable (the router `dul` picks the right one)");
        const int rc = run();
        if (finish) finish();
        return rc;
      }
  } catch (const Stopped& e) {
    spdlog::warn("{}", e.what());
    return 128 + e.signal;  // as a shell reports a signal; a scheduler tells it from a failure
  } catch (const Error& e) {
    spdlog::error("{}", e.what());
    return 1;
  } catch (const std::filesystem::filesystem_error& e) {
    // Read-only folders, full disks, missing paths: the user's environment, not a bug.
    // what(): "filesystem error: cannot create directories: Permission denied [/runs/x]".
    std::string what = e.what();
    if (what.rfind("filesystem error: ", 0) == 0) what = what.substr(18);
    spdlog::error("{}", what);
    return 1;
  } catch (const std::exception& e) {
    spdlog::error("internal error: {}", e.what());
    return 1;
  }
  return 2;
}

}  // namespace dul::apps
