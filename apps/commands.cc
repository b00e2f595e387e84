#include <map>
#include <string>

#include "apps/command.h"
#include "core/error.h"

namespace dul::apps {

const std::vector<Command>& commands() {
  static const std::vector<Command> table = [] {
    const std::map<std::string, Setup> setups = {
        {"demo", setup_demo},         {"train", setup_train},     {"eval", setup_eval},
        {"eval-descriptors", setup_eval_descriptors},             {"descriptors", setup_descriptors},
        {"export", setup_export},     {"render", setup_render},   {"render-dataset", setup_render_dataset},
        {"priors", setup_priors},     {"synth", setup_synth},     {"data", setup_data},
        {"sweep", setup_sweep},       {"select-t", setup_select_t}, {"plugins", setup_plugins},
        {"config", setup_config},     {"weights", setup_weights},
    };
    std::vector<Command> out = command_table();
    for (Command& c : out) {
      auto it = setups.find(c.name);
      if (it == setups.end()) throw Error(std::string("apps/commands.cc: no setup for the command '") + c.name + "'");
      c.setup = it->second;
    }
    if (out.size() != setups.size()) throw Error("apps/commands.cc: a setup for a command missing from apps/command_table.cc");
    return out;
  }();
  return table;
}

}  // namespace dul::apps
