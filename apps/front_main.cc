// dul: the front end. It links no LibTorch, so the commands that need no tensors start at once
// (plugins, config, data check, weights inspect and diff, and the help); every other command
// is handed, arguments unchanged, to dul-torch beside this executable (execv: same process id,
// same exit status). docs/performance.md has the start-up times.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "apps/cli_main.h"

namespace {

namespace fs = std::filesystem;

// Whether the front end runs this command line itself. Global options come before the
// command; `--help` anywhere before it is the front end's too (it lists every command).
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
  // An unknown command: the front end's usage error names the commands.
  for (const auto& c : dul::apps::command_table())
    if (cmd == c.name) return false;
  return true;
}

std::string full_executable() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ((ec ? fs::path("dul") : self).parent_path() / "dul-torch").string();
}

std::vector<dul::apps::Command> front_commands() {
  const std::map<std::string, dul::apps::Setup> here = {{"plugins", dul::apps::setup_plugins},
                                                        {"config", dul::apps::setup_config},
                                                        {"data", dul::apps::setup_data},
                                                        {"weights", dul::apps::setup_weights_files}};
  std::vector<dul::apps::Command> out = dul::apps::command_table();
  for (auto& c : out)
    if (auto it = here.find(c.name); it != here.end()) c.setup = it->second;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (!runs_here(argc, argv)) {
    const std::string exe = full_executable();
    ::execv(exe.c_str(), argv);
    std::fprintf(stderr, "dul: cannot run %s: %s (it is built beside dul: cmake --build --preset release)\n", exe.c_str(),
                 std::strerror(errno));
    return 1;
  }
  dul::apps::CliHooks hooks;
  hooks.require_factories = false;  // the factories are dul-torch's
  return dul::apps::run_cli(argc, argv, front_commands(), hooks);
}
