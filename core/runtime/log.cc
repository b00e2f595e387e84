#include "core/runtime/log.h"

#include <unistd.h>

#include <cstdlib>

#include <spdlog/sinks/stdout_color_sinks.h>

#include "core/error.h"

namespace dul {

bool stderr_is_tty() { return ::isatty(STDERR_FILENO) == 1; }

void init_logging(const std::string& level) {
  std::string name = level;
  const char* env = std::getenv("DUL_LOG_LEVEL");
  if (env && *env) name = env;
  auto lvl = spdlog::level::from_str(name);
  if (lvl == spdlog::level::off && name != "off")
    throw Error(std::string(env && *env ? "environment variable DUL_LOG_LEVEL='" + name + "'" : "--log-level " + name) +
                ": unknown log level (trace, debug, info, warn, error, off)");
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
