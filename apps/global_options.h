// The options that come before the command (`dul --threads 2 train ...`), each taking one value.
// The executables' parser (apps/cli_main.cc) declares them by these names; the router
// (apps/router_main.cc) skips them by the same names to find the command.
#pragma once

#include <string>

namespace dul::apps {

inline constexpr const char* kThreadsOption = "--threads";
inline constexpr const char* kLogLevelOption = "--log-level";
inline constexpr const char* kGlobalOptions[] = {kThreadsOption, kLogLevelOption};

// How many words the global option at argv[i] takes: 2 (`--threads 2`), 1 (`--threads=2`, or
// `-h` / `--help`, which the help handles), 0 when argv[i] is none of them.
inline int global_option_words(int argc, char** argv, int i) {
  const std::string a = argv[i];
  if (a == "-h" || a == "--help") return 1;
  for (const char* o : kGlobalOptions) {
    if (a == o) return i + 1 < argc ? 2 : 1;
    if (a.rfind(std::string(o) + "=", 0) == 0) return 1;
  }
  return 0;
}

}  // namespace dul::apps
