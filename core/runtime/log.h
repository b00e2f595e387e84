// Leveled logging to stderr through spdlog; use spdlog::info(...) and friends directly.
#pragma once

#include <string>

#include <spdlog/spdlog.h>

namespace dul {

// Level names: trace, debug, info, warn, error, off. DUL_LOG_LEVEL overrides `level` when set.
// Throws Error for an unknown name.
void init_logging(const std::string& level = "info");
bool stderr_is_tty();

}  // namespace dul
