// Running an external program (COLMAP) with arguments, extra environment, a timeout, and its
// output captured in a log file.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace dul {

struct SubprocessResult {
  int exit_code = -1;  // -1 when killed by a signal or timed out
  bool timed_out = false;
  double seconds = 0;
};

// Runs argv[0] (searched on PATH) with argv, stdout and stderr appended to `log_path`.
// Throws Error when the program cannot be started.
SubprocessResult run_subprocess(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env,
                                const std::string& log_path, double timeout_s);

// The full path of an executable on PATH, or "" when absent.
std::string find_executable(const std::string& name);

}  // namespace dul
