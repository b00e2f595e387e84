// What every plugin offers without being built: its name, one-line doc and options schema, per
// family. Torch-free, so that dul-lite (apps/lite_main.cc) can list plugins and resolve configs
// without loading LibTorch. A plugin declares its schema beside its options, in a
// torch-free `*_options.h`:
//
//   inline const PluginSchema<LoraOptions> kLoraSchema("module", "lora", "LoRA adapters ...");
//
// and its factory where its torch code is (core/registry/registry.h):
//
//   const Registration<ModuleFamily, LoraOptions> kLora(kLoraSchema, make_lora);
#pragma once

#include <functional>
#include <map>
#include <string>
#include <typeinfo>
#include <vector>

#include "core/config/component.h"
#include "core/config/fields.h"
#include "core/error.h"

namespace dul {

struct PluginInfo {
  std::string name;
  std::string doc;           // one line
  std::string source;        // the file that declared it
  std::string options_type;  // typeid name of its options struct
  // Strictly parses the plugin's keys (everything but `type`) and returns them with defaults.
  std::function<ConfigNode(const ConfigNode& options, const std::string& path)> resolve;
  std::function<std::vector<KeyDoc>()> schema;
  bool has_factory = false;  // a factory is linked (core/registry/registry.h; none in dul-lite)
};

// One family's plugins, by name.
class PluginFamily {
 public:
  explicit PluginFamily(std::string name) : name_(std::move(name)) {}
  const std::string& name() const { return name_; }
  std::vector<const PluginInfo*> plugins() const;  // sorted by name
  const PluginInfo* find(const std::string& plugin) const;
  std::vector<std::string> names() const;
  // Throws RegistryError: "unknown <family> 'x'; available: a, b".
  [[noreturn]] void unknown(const std::string& plugin, const std::string& where) const;

  // Registration (static initialisation); errors are recorded for verify_registries().
  PluginInfo* add(PluginInfo info);
  PluginInfo* find_mutable(const std::string& plugin);

 private:
  std::string name_;
  std::map<std::string, PluginInfo> plugins_;
};

// The families, with a one-line doc each, in display order.
const std::vector<std::pair<std::string, std::string>>& family_docs();
// A family's catalog, or nullptr when no plugin of it is declared.
const PluginFamily* find_family(const std::string& name);
// Throws RegistryError if `name` is not one of family_docs().
const PluginFamily* family_or_throw(const std::string& name);
// The catalog entry of a family, created on first use (registration only).
PluginFamily& family_for_registration(const std::string& name);

// Registration problems seen during static initialisation (duplicates, a factory whose options
// differ from its schema's); empty when all is well.
std::vector<std::string>& registration_errors();
// Throws RegistryError listing them. `require_factories`: also every declared plugin must have
// a factory linked (dul-torch; dul-lite has none).
void verify_registries(bool require_factories = true);

// Options for plugins without keys.
struct NoOptions {
  template <class V>
  void visit(V&) {}
};

template <class Options>
struct PluginSchema {
  PluginSchema(const char* family_name, const char* plugin, const char* doc, const char* source = __builtin_FILE())
      : family(family_name), name(plugin) {
    PluginInfo info;
    info.name = plugin;
    info.doc = doc;
    info.source = source;
    info.options_type = typeid(Options).name();
    info.resolve = [](const ConfigNode& options, const std::string& path) {
      return write_options(parse_options<Options>(options, path));
    };
    info.schema = [] { return describe_options<Options>(); };
    family_for_registration(family).add(std::move(info));
  }
  const char* family;
  const char* name;
};

}  // namespace dul
