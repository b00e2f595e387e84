// The environment's switches and numbers, read one way everywhere. Header-only and libc-only,
// so the router `dul`, which links no library of ours, reads them as the processes that link dul.
#pragma once

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <string>

#include "core/error.h"

namespace dul {

// 1 on (unset, empty, "1", "on", "true"), 0 off ("0", "off", "false"), -1 anything else.
inline int env_switch_state(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return 1;
  for (const char* off : {"0", "off", "false"})
    if (std::strcmp(v, off) == 0) return 0;
  for (const char* on : {"1", "on", "true"})
    if (std::strcmp(v, on) == 0) return 1;
  return -1;
}

// The switch's state; a value that is neither is a ConfigError naming the variable. (Static
// initialisers, which cannot report, read env_switch_state and take "on" for a bad value; the
// CLI then refuses it through check_env_switches before any work.)
inline bool env_switch_on(const char* name) {
  const int s = env_switch_state(name);
  if (s < 0)
    throw ConfigError(std::string("environment variable ") + name + "='" + std::getenv(name) +
                      "': expected 0, off or false (off), or 1, on or true (on)");
  return s == 1;
}

// The same for a switch that is off when unset or empty.
inline bool env_switch_on_default_off(const char* name) {
  const char* v = std::getenv(name);
  return v && *v && env_switch_on(name);
}

// Every on/off switch of dul's processes.
inline constexpr const char* kOnOffSwitches[] = {"DUL_HUGE_PAGES", "DUL_KEEP_FREED_MEMORY", "DUL_FLUSH_DENORMALS"};
inline void check_env_switches() {
  for (const char* name : kOnOffSwitches) env_switch_on(name);
}

// An integer variable in [lo, hi]: `fallback` when unset or empty; anything else (not a number,
// trailing text, out of range) is a ConfigError that names the variable, its value and the range.
inline int64_t env_integer(const char* name, int64_t fallback, int64_t lo, int64_t hi) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  errno = 0;
  char* end = nullptr;
  const long long x = std::strtoll(v, &end, 10);
  if (end == v || *end || errno == ERANGE || x < lo || x > hi)
    throw ConfigError(std::string("environment variable ") + name + "='" + v + "': expected an integer in [" +
                      std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<int64_t>(x);
}

// A variable that takes one of `choices`: `fallback` when unset or empty; any other value is a
// ConfigError naming the variable, its value and `expected` (what the choices mean).
inline std::string env_choice(const char* name, std::initializer_list<const char*> choices, const char* fallback,
                              const char* expected) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  for (const char* c : choices)
    if (std::strcmp(v, c) == 0) return v;
  throw ConfigError(std::string("environment variable ") + name + "='" + v + "': expected " + expected);
}

}  // namespace dul
