// An on-by-default switch read from the environment: off when the variable is "0", "off" or
// "false", on otherwise (unset included). Header-only and libc-only, so the router `dul`, which
// links no library of ours, reads its switches the same way as the processes that link dul.
#pragma once

#include <cstdlib>
#include <cstring>

namespace dul {

inline bool env_switch_on(const char* name) {
  const char* v = std::getenv(name);
  return !(v && (std::strcmp(v, "0") == 0 || std::strcmp(v, "off") == 0 || std::strcmp(v, "false") == 0));
}

}  // namespace dul
