// dul: the router. It links neither LibTorch nor OpenCV, so it starts in about a millisecond,
// and hands the command line, unchanged, to one of the two executables beside it (execv: the
// same process id, the same exit status): dul-lite (apps/front_main.cc, no LibTorch) for the
// commands that need no tensors (plugins, config, data check, weights inspect and diff, the
// help), dul-torch (apps/main.cc) for every other. docs/performance.md has the start-up times.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "apps/command.h"

namespace {

namespace fs = std::filesystem;

// Whether dul-lite runs this command line. Global options come before the
// command; `--help` before it is dul-lite's too (it lists every command).
bool runs_here(int argc, char** argv) {
  int i = 1;
  while (i < argc) {
    const std::string a = argv[i];
    if (a == "--threads" || a == "--log-level") {
      i += 2;
    } else if (a.rfind("--threads=", 0) == 0 || a.rfind("--log-level=", 0) == 0 || a == "-h" || a == "--help") {
      ++i;
    } else {
      break;
    }
  }
  if (i >= argc) return true;  // the help, or the usage error of no command
  const std::string cmd = argv[i];
  std::string sub;  // the first word after the command
  for (int j = i + 1; j < argc && sub.empty(); ++j)
    if (argv[j][0] != '-') sub = argv[j];
  if (cmd == "plugins" || cmd == "config") return true;
  if (cmd == "data") return sub == "check";
  if (cmd == "weights") return sub == "inspect" || sub == "diff";
  // An unknown command: dul-lite's usage error names the commands.
  for (const auto& c : dul::apps::command_table())
    if (cmd == c.name) return false;
  return true;
}

// `name` beside this executable.
std::string beside_me(const char* name) {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ((ec ? fs::path("dul") : self).parent_path() / name).string();
}

}  // namespace

int main(int argc, char** argv) {
  const std::string exe = beside_me(runs_here(argc, argv) ? "dul-lite" : "dul-torch");
  ::execv(exe.c_str(), argv);
  std::fprintf(stderr, "dul: cannot run %s: %s (it is built beside dul: cmake --build --preset release)\n", exe.c_str(),
               std::strerror(errno));
  return 1;
}
