// Plugin factories, one registry per family (module, loss, dataset, renderer, prior, optimizer,
// scheduler, hook, metric). The names, docs and options schemas are in the torch-free catalog
// (core/registry/plugin_catalog.h); a plugin registers its factory from its own source file:
//
//   const Registration<OptimizerFamily, AdamWOptions> kAdamW(kAdamWSchema, make_adamw);
//
// where kAdamWSchema is the PluginSchema in its `*_options.h` and make_adamw(const AdamWOptions&,
// BuildContext&) returns std::shared_ptr<Product>. A factory that takes what other components
// provide declares it as a third argument (core/registry/build_context.h):
//
//   const Registration<ModuleFamily, LoraOptions> kLora(kLoraSchema, make_lora, Wiring::needing<ControlNetModule>());
// A plugin that dul-lite need not know (a
// test's own) may give its name and doc here instead: Registration<F, O>("name", "doc", make).
// All plugin objects are linked into the shared libdul, so these static registrations always
// run; a test asserts every expected name. Problems are recorded and reported by
// verify_registries() (called by main and the tests) instead of aborting during static init.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/config/component.h"
#include "core/config/fields.h"
#include "core/error.h"
#include "core/registry/build_context.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

template <class Family>
class Registry final {
 public:
  using Product = typename Family::Product;
  using Factory =
      std::function<std::shared_ptr<Product>(const ConfigNode& options, const std::string& path, BuildContext& ctx)>;
  struct Entry {
    const PluginInfo* info = nullptr;
    Factory make;
    Wiring wiring;
  };

  static Registry& instance() {
    static Registry r;
    return r;
  }

  // The factory of a declared plugin (its schema must name the same options type).
  template <class Options, class Fn>
  void add(const std::string& plugin, const std::string& source, Fn make, Wiring wiring = {}) {
    PluginInfo* info = family_for_registration(Family::name).find_mutable(plugin);
    if (!info) {
      registration_errors().push_back(std::string(Family::name) + " factory '" + plugin + "' (" + source +
                                      ") has no schema");
      return;
    }
    if (info->options_type != typeid(Options).name())
      registration_errors().push_back(std::string(Family::name) + " factory '" + plugin + "' (" + source +
                                      ") takes other options than its schema (" + info->source + ")");
    if (entries_.count(plugin)) {
      registration_errors().push_back("duplicate " + std::string(Family::name) + " factory '" + plugin + "' (" +
                                      source + ")");
      return;
    }
    info->has_factory = true;
    Entry& e = entries_[plugin];
    e.info = info;
    e.wiring = std::move(wiring);
    const Wiring* declared = &e.wiring;  // std::map: the entry stays where it is
    const std::string who = std::string(Family::name) + " '" + plugin + "'";
    e.make = [make, declared, who](const ConfigNode& options, const std::string& path, BuildContext& ctx) {
      Options o = parse_options<Options>(options, path);
      BuildContext::Building held_to(ctx, who, *declared);
      return std::shared_ptr<Product>(make(o, ctx));
    };
  }

  std::vector<const PluginInfo*> plugins() const {
    std::vector<const PluginInfo*> out;
    for (const auto& kv : entries_) out.push_back(kv.second.info);
    return out;
  }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& kv : entries_) out.push_back(kv.first);
    return out;
  }
  const PluginInfo* find(const std::string& plugin) const {
    auto it = entries_.find(plugin);
    return it == entries_.end() ? nullptr : it->second.info;
  }
  const Entry& get(const std::string& plugin, const std::string& where = "") const {
    auto it = entries_.find(plugin);
    if (it == entries_.end()) family_for_registration(Family::name).unknown(plugin, where);
    return it->second;
  }

  // Builds the component a config section selects.
  std::shared_ptr<Product> build(const ComponentConfig& spec, BuildContext& ctx) const {
    const std::string where = spec.options.loc().str();
    return get(spec.type, where).make(spec.options, spec.path, ctx);
  }

 private:
  Registry() = default;
  std::map<std::string, Entry> entries_;
};

// Static self-registration of a factory; problems are recorded for verify_registries().
template <class Family, class Options>
struct Registration {
  template <class Fn>
  Registration(const PluginSchema<Options>& schema, Fn make, Wiring wiring = {},
               const char* source = __builtin_FILE()) {
    if (std::string(schema.family) != Family::name)
      registration_errors().push_back(std::string(Family::name) + " factory '" + schema.name + "' (" + source +
                                      ") has a schema of family '" + schema.family + "'");
    Registry<Family>::instance().template add<Options>(schema.name, source, std::move(make), std::move(wiring));
  }
  // Schema and factory at once: for plugins that dul-lite need not list.
  template <class Fn>
  Registration(const char* plugin, const char* doc, Fn make, Wiring wiring = {}, const char* source = __builtin_FILE())
      : Registration(PluginSchema<Options>(Family::name, plugin, doc, source), std::move(make), std::move(wiring),
                     source) {}
};

// Builds a component through its family's registry.
template <class Family>
std::shared_ptr<typename Family::Product> build_component(const ComponentConfig& spec, BuildContext& ctx) {
  return Registry<Family>::instance().build(spec, ctx);
}

}  // namespace dul
