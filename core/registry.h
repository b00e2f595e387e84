// Plugin registries: one per family (module, loss, dataset, renderer, prior, optimizer,
// scheduler, hook, metric). A plugin registers itself from its own source file:
//
//   const Registration<OptimizerFamily, AdamWOptions> kAdamW(
//       "adamw", "AdamW: Adam with decoupled weight decay", make_adamw);
//
// where make_adamw(const AdamWOptions&, BuildContext&) returns std::shared_ptr<Product>.
// All plugin objects are linked into the shared libdul, so these static registrations always
// run; a test asserts every expected name. Duplicate names are recorded and reported by
// verify_registries() (called by main and the tests) instead of aborting during static init.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/build_context.h"
#include "core/config/component.h"
#include "core/config/fields.h"
#include "core/error.h"

namespace dul {

// What every plugin offers without being built.
struct PluginInfo {
  std::string name;
  std::string doc;     // one line
  std::string source;  // the file that registered it
  // Strictly parses the plugin's keys (everything but `type`) and returns them with defaults.
  std::function<ConfigNode(const ConfigNode& options, const std::string& path)> resolve;
  std::function<std::vector<KeyDoc>()> schema;
};

class FamilyBase {
 public:
  explicit FamilyBase(std::string name);
  virtual ~FamilyBase() = default;
  const std::string& name() const { return name_; }
  virtual std::vector<const PluginInfo*> plugins() const = 0;  // sorted by name
  virtual const PluginInfo* find(const std::string& plugin) const = 0;
  std::vector<std::string> names() const;
  // Throws RegistryError: "unknown <family> 'x'; available: a, b".
  [[noreturn]] void unknown(const std::string& plugin, const std::string& where) const;

 private:
  std::string name_;
};

// The families, with a one-line doc each, in display order.
const std::vector<std::pair<std::string, std::string>>& family_docs();
// A family's registry, or nullptr when no plugin of it is linked.
const FamilyBase* find_family(const std::string& name);
// Throws RegistryError if `name` is not one of family_docs().
const FamilyBase* family_or_throw(const std::string& name);

// Registration problems seen during static initialisation (duplicates); empty when all is well.
std::vector<std::string>& registration_errors();
void verify_registries();

// Options for plugins without keys.
struct NoOptions {
  template <class V>
  void visit(V&) {}
};

template <class Family>
class Registry final : public FamilyBase {
 public:
  using Product = typename Family::Product;
  using Factory = std::function<std::shared_ptr<Product>(const ConfigNode& options,
                                                         const std::string& path, BuildContext& ctx)>;
  struct Entry : PluginInfo {
    Factory make;
  };

  static Registry& instance() {
    static Registry r;
    return r;
  }

  // Throws RegistryError if the name is taken.
  void add(Entry e) {
    auto it = entries_.find(e.name);
    if (it != entries_.end())
      throw RegistryError("duplicate " + name() + " plugin '" + e.name + "' (registered by " +
                          it->second.source + " and by " + e.source + ")");
    std::string key = e.name;
    entries_.emplace(std::move(key), std::move(e));
  }

  // Typed registration: Options is parsed strictly, validated, then handed to `make`.
  template <class Options, class Fn>
  void add(const std::string& plugin, const std::string& doc, const std::string& source, Fn make) {
    Entry e;
    e.name = plugin;
    e.doc = doc;
    e.source = source;
    e.resolve = [](const ConfigNode& options, const std::string& path) {
      return write_options(parse_options<Options>(options, path));
    };
    e.schema = [] { return describe_options<Options>(); };
    e.make = [make](const ConfigNode& options, const std::string& path, BuildContext& ctx) {
      Options o = parse_options<Options>(options, path);
      return std::shared_ptr<Product>(make(o, ctx));
    };
    add(std::move(e));
  }

  std::vector<const PluginInfo*> plugins() const override {
    std::vector<const PluginInfo*> out;
    for (const auto& kv : entries_) out.push_back(&kv.second);
    return out;
  }
  const PluginInfo* find(const std::string& plugin) const override {
    auto it = entries_.find(plugin);
    return it == entries_.end() ? nullptr : &it->second;
  }
  const Entry& get(const std::string& plugin, const std::string& where = "") const {
    auto it = entries_.find(plugin);
    if (it == entries_.end()) unknown(plugin, where);
    return it->second;
  }

  // Builds the component a config section selects.
  std::shared_ptr<Product> build(const ComponentConfig& spec, BuildContext& ctx) const {
    const std::string where = spec.options.loc().str();
    return get(spec.type, where).make(spec.options, spec.path, ctx);
  }

 private:
  Registry() : FamilyBase(Family::name) {}
  std::map<std::string, Entry> entries_;
};

// Static self-registration; duplicates are recorded for verify_registries().
template <class Family, class Options>
struct Registration {
  template <class Fn>
  Registration(const char* plugin, const char* doc, Fn make, const char* source = __builtin_FILE()) {
    try {
      Registry<Family>::instance().template add<Options>(plugin, doc, source, std::move(make));
    } catch (const RegistryError& e) {
      registration_errors().push_back(e.what());
    }
  }
};

// Builds a component through its family's registry.
template <class Family>
std::shared_ptr<typename Family::Product> build_component(const ComponentConfig& spec, BuildContext& ctx) {
  return Registry<Family>::instance().build(spec, ctx);
}

}  // namespace dul
