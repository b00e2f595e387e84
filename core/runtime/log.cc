// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/runtime/log.h"

#include <unistd.h>

#include <cstdlib>
#include <string>

#include <spdlog/sinks/stdout_color_sinks.h>

#include "core/error.h"
#include "core/runtime/env_switch.h"

namespace dul {

bool stderr_is_tty() { return ::isatty(STDERR_FILENO) == 1; }

void init_logging(const std::string& level) {
  // DUL_LOG_LEVEL, when set, stands over --log-level.
  const std::string env =
      env_choice("DUL_LOG_LEVEL", {"trace", "debug", "info", "warn", "warning", "error", "err", "critical", "off"}, "",
                 "a log level (trace, debug, info, warn, error, off)");
  const std::string name = env.empty() ? level : env;
  auto lvl = spdlog::level::from_str(name);
  if (lvl == spdlog::level::off && name != "off")
    throw Error("--log-level " + name + ": unknown log level (trace, debug, info, warn, error, off)");
  static bool installed = false;
  if (!installed) {
    auto logger = spdlog::stderr_color_mt("dul");
    logger->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    spdlog::set_default_logger(logger);
    installed = true;
  }
  spdlog::set_level(lvl);
}

}  // namespace dul
