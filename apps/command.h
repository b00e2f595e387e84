// The subcommand table's types. Each subcommand lives in its own apps/cmd_<name>.cc and exposes
// a setup function that declares its options on a CLI11 subcommand and returns the function
// that runs it (an exit code: 0 ok, 1 failure, 2 usage or not implemented).
//
// Two executables share them: dul-lite (apps/front_main.cc) links no LibTorch and runs the
// commands that need no tensors, dul-torch (apps/main.cc) every command; the router `dul`
// (apps/router_main.cc) picks one by the table's `lite` column.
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

struct Command {
  const char* name;
  const char* summary;
  // Which forms of the command dul-lite runs: "" none, "*" all, else the first words after the
  // command that it runs, separated by spaces ("check": `data check` only).
  const char* lite;
  Setup setup;  // null: listed in the help only (dul-lite: the router hands it to dul-torch)
};

// Whether dul-lite runs `command` with `sub`, the first word after it (empty if none).
bool runs_in_lite(const Command& command, const std::string& sub);

// Every command's name and summary, in help order (apps/command_table.cc, torch-free).
const std::vector<Command>& command_table();
// The table with every setup (apps/commands.cc: the full executable).
const std::vector<Command>& commands();

// Declared by each apps/cmd_*.cc.
Runner setup_plugins(CLI::App& sub);
Runner setup_config(CLI::App& sub);
Runner setup_weights(CLI::App& sub);
Runner setup_weights_files(CLI::App& sub);  // inspect and diff only: torch-free
Runner setup_demo(CLI::App& sub);
Runner setup_synth(CLI::App& sub);
Runner setup_data(CLI::App& sub);
Runner setup_render(CLI::App& sub);
Runner setup_render_dataset(CLI::App& sub);
Runner setup_priors(CLI::App& sub);
Runner setup_eval_descriptors(CLI::App& sub);
Runner setup_train(CLI::App& sub);
Runner setup_eval(CLI::App& sub);
Runner setup_descriptors(CLI::App& sub);
Runner setup_select_t(CLI::App& sub);
Runner setup_export(CLI::App& sub);
Runner setup_sweep(CLI::App& sub);

}  // namespace dul::apps
