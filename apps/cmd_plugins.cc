// dul plugins [--family F]: every registered plugin name with its one-line description.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apps/cmd_plugins.h"
#include "core/registry/plugin_catalog.h"

namespace dul::apps {

Runner setup_plugins(CLI::App& sub) {
  auto family = std::make_shared<std::string>();
  auto names_only = std::make_shared<bool>(false);
  sub.add_option("--family", *family,
                 "only this family (module, loss, dataset, renderer, prior, "
                 "optimizer, scheduler, hook, metric)");
  sub.add_flag("--names", *names_only, "print bare names, one per line");
  return [=] {
    if (!family->empty()) family_or_throw(*family);  // an unknown family is an error naming them
    for (const auto& [name, doc] : family_docs()) {
      if (!family->empty() && name != *family) continue;
      const PluginFamily* fam = find_family(name);
      std::vector<const PluginInfo*> plugins = fam ? fam->plugins() : std::vector<const PluginInfo*>{};
      if (*names_only) {
        for (const PluginInfo* p : plugins) fmt::print("{}\n", p->name);
        continue;
      }
      fmt::print("{} ({}): {}\n", name, plugins.size(), doc);
      size_t width = 0;
      for (const PluginInfo* p : plugins) width = std::max(width, p->name.size());
      for (const PluginInfo* p : plugins) fmt::print("  {:<{}}  {}\n", p->name, width, p->doc);
      if (plugins.empty()) fmt::print("  (none registered)\n");
    }
    return 0;
  };
}

const CommandSetup kPluginsSetup("plugins", setup_plugins, Reach::LiteToo);

}  // namespace dul::apps
