// Commands register themselves, as plugins do. A command is two files:
//   apps/cmd_<name>.h   its declaration, torch-free: name, summary, help group and which forms
//                       dul-lite runs. Every executable compiles every such header
//                       (generated/all_command_declarations.cc), so the router, dul-lite and
//                       dul-torch all know every command.
//   apps/cmd_<name>.cc  its setup, which declares its options on a CLI11 subcommand and returns
//                       the function that runs it (an exit code: 0 ok, 1 failure, 2 usage).
//
//   inline const CommandDeclaration kDemoCommand({"demo", "run the method end to end", kRunGroup, ""});
//   const CommandSetup kDemoSetup("demo", setup_demo, Reach::TorchOnly);
//
// Three executables share them: the router `dul` (apps/router_main.cc: declarations only)
// hands a command line to dul-lite (apps/lite_main.cc, no LibTorch) when the declaration says
// dul-lite runs that form, else to dul-torch (apps/torch_main.cc, every setup).
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace dul::apps {

using Runner = std::function<int()>;
using Setup = Runner (*)(CLI::App& sub);

// The help's groups, in the order `dul --help` shows them.
inline constexpr const char* kRunGroup = "Run the method";
inline constexpr const char* kDataGroup = "Data and stage 1";
inline constexpr const char* kInspectGroup = "Inspect";

struct CommandInfo {
  const char* name;
  const char* summary;
  const char* group;  // one of the groups above
  // Which forms of the command dul-lite runs: "" none, "*" all, else the first words after the
  // command that it runs, separated by spaces ("check": `data check` only).
  const char* lite;
};

struct Command {
  CommandInfo info;
  Setup setup = nullptr;  // null: listed in the help only (dul-lite: the router hands it to dul-torch)
};

// From a command's torch-free header (an inline variable, so one per program).
struct CommandDeclaration {
  explicit CommandDeclaration(const CommandInfo& info, const char* source = __builtin_FILE());
};

// Where a setup runs. LiteToo: its source is torch-free and dul-lite compiles it as well
// (cmake/front_end.cmake finds such sources by this word); a TorchOnly setup of the same
// command supersedes it in dul-torch (`weights`: inspect and diff in dul-lite, keys and check
// too in dul-torch).
enum class Reach { TorchOnly, LiteToo };

struct CommandSetup {
  CommandSetup(const char* command, Setup setup, Reach reach, const char* source = __builtin_FILE());
};

// Whether dul-lite runs `command` with `sub`, the first word after it (empty if none).
bool runs_in_lite(const CommandInfo& command, const std::string& sub);

// Every declared command, in help order (by group, then name). Throws Error on a declaration
// problem (two of one name, an unknown group).
std::vector<CommandInfo> declared_commands();
// The declared commands with the setups linked into this executable, in help order. Throws
// Error where a setup names no declared command or two of one reach are linked; `lite`: also
// where a form the declaration gives dul-lite has no LiteToo setup, or the reverse.
std::vector<Command> linked_commands(bool lite);

}  // namespace dul::apps
