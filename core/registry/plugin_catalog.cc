// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/registry/plugin_catalog.h"

#include <algorithm>

namespace dul {
namespace {

std::map<std::string, PluginFamily>& family_table() {
  static std::map<std::string, PluginFamily> table;
  return table;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

bool known_family(const std::string& name) {
  const auto& docs = family_docs();
  return std::any_of(docs.begin(), docs.end(), [&](const auto& d) { return d.first == name; });
}

}  // namespace

const std::vector<std::pair<std::string, std::string>>& family_docs() {
  static const std::vector<std::pair<std::string, std::string>> docs = {
      {"module", "model components (VAE, ControlNet, LoRA, prompt encoder, heads, decoders)"},
      {"loss", "training objectives, combined by the trainer"},
      {"dataset", "benchmark and synthetic data sources"},
      {"renderer", "stage-1 visual prompt renderers (UAV images to pseudo-satellite orthophoto)"},
      {"prior", "structural prior sources (edges, semantics, depth)"},
      {"optimizer", "optimizers of the trainable parameters"},
      {"scheduler", "learning-rate schedules"},
      {"hook", "trainer hooks around train, epoch and step"},
      {"metric", "retrieval metrics and protocols"},
  };
  return docs;
}

std::vector<const PluginInfo*> PluginFamily::plugins() const {
  std::vector<const PluginInfo*> out;
  for (const auto& kv : plugins_) out.push_back(&kv.second);
  return out;
}

const PluginInfo* PluginFamily::find(const std::string& plugin) const {
  auto it = plugins_.find(plugin);
  return it == plugins_.end() ? nullptr : &it->second;
}

PluginInfo* PluginFamily::find_mutable(const std::string& plugin) {
  auto it = plugins_.find(plugin);
  return it == plugins_.end() ? nullptr : &it->second;
}

std::vector<std::string> PluginFamily::names() const {
  std::vector<std::string> out;
  for (const auto& kv : plugins_) out.push_back(kv.first);
  return out;
}

void PluginFamily::unknown(const std::string& plugin, const std::string& where) const {
  std::vector<std::string> n = names();
  std::string msg = (where.empty() ? "" : where + ": ") + "unknown " + name_ + " '" + plugin + "'";
  std::string guess = detail::closest(plugin, n);
  if (!guess.empty()) msg += " (did you mean '" + guess + "'?)";
  msg += n.empty() ? "; no " + name_ + " plugins are linked" : "; available: " + join(n);
  throw RegistryError(msg);
}

PluginInfo* PluginFamily::add(PluginInfo info) {
  auto it = plugins_.find(info.name);
  if (it != plugins_.end()) {
    registration_errors().push_back("duplicate " + name_ + " plugin '" + info.name + "' (declared by " +
                                    it->second.source + " and by " + info.source + ")");
    return &it->second;
  }
  std::string key = info.name;
  return &plugins_.emplace(std::move(key), std::move(info)).first->second;
}

PluginFamily& family_for_registration(const std::string& name) {
  if (!known_family(name)) registration_errors().push_back("a plugin of unknown family '" + name + "'");
  auto it = family_table().find(name);
  if (it == family_table().end()) it = family_table().emplace(name, PluginFamily(name)).first;
  return it->second;
}

const PluginFamily* find_family(const std::string& name) {
  auto it = family_table().find(name);
  return it == family_table().end() ? nullptr : &it->second;
}

const PluginFamily* family_or_throw(const std::string& name) {
  if (!known_family(name)) {
    std::vector<std::string> names;
    for (const auto& d : family_docs()) names.push_back(d.first);
    throw RegistryError("unknown plugin family '" + name + "'; families: " + join(names));
  }
  return find_family(name);
}

std::vector<std::string>& registration_errors() {
  static std::vector<std::string> errors;
  return errors;
}

void verify_registries(bool require_factories) {
  std::vector<std::string> errors = registration_errors();
  if (require_factories)
    for (const auto& [family, fam] : family_table())
      for (const PluginInfo* p : fam.plugins())
        if (!p->has_factory)
          errors.push_back(family + " plugin '" + p->name + "' (" + p->source + ") has a schema but no factory linked");
  if (errors.empty()) return;
  std::string msg = "plugin registration failed:";
  for (const auto& e : errors) msg += "\n  " + e;
  throw RegistryError(msg);
}

// ---- ComponentConfig ---------------------------------------------------------------------------

namespace {

const PluginInfo& lookup(const ComponentConfig& v, const SourceLoc& loc, const std::string& path) {
  const PluginFamily* fam = family_or_throw(v.family);
  const std::string where = loc.str() + ": " + join_path(path, "type");
  if (!fam) throw ConfigError(where + ": no " + v.family + " plugins are linked into this build");
  const PluginInfo* info = fam->find(v.type);
  if (!info) {
    try {
      fam->unknown(v.type, where);
    } catch (const RegistryError& e) {
      throw ConfigError(e.what());
    }
  }
  return *info;
}

}  // namespace

void Field<ComponentConfig>::read(const ConfigNode& n, ComponentConfig& v, const std::string& path) {
  v.path = path;
  SourceLoc type_loc = n.loc();
  ConfigNode options = ConfigNode::map(n.loc());
  if (n.is_null()) {
    // defaults
  } else if (n.is_scalar()) {
    v.type = n.text();  // shorthand: `optim: sgd`
  } else if (n.is_map()) {
    for (const auto& e : n.entries()) {
      if (e.key == "type") {
        if (!e.value.is_scalar()) detail::type_error(e.value, join_path(path, "type"), "a plugin name");
        v.type = e.value.text();
        type_loc = e.value.loc();
      } else {
        options.entries().push_back(e);
      }
    }
  } else {
    detail::type_error(n, path, "a component (a mapping with `type:` or a plugin name)");
  }
  if (v.type == "none") {
    if (!v.optional)
      throw ConfigError(type_loc.str() + ": " + join_path(path, "type") + ": this " + v.family + " cannot be 'none'");
    if (!options.entries().empty())
      throw ConfigError(options.entries().front().key_loc.str() + ": " +
                        join_path(path, options.entries().front().key) + ": a component of type 'none' takes no keys");
    v.options = options;
    return;
  }
  if (v.type.empty())
    throw ConfigError(n.loc().str() + ": " + path + ": needs `type:` (a " + v.family + " plugin name)");
  const PluginInfo& info = lookup(v, type_loc, path);
  info.resolve(options, path);  // strict check now, so errors surface before anything is built
  v.options = std::move(options);
}

ConfigNode Field<ComponentConfig>::write(const ComponentConfig& v) {
  ConfigNode out = ConfigNode::map();
  out.set("type", ConfigNode::scalar(v.type));
  if (!v.enabled()) return out;
  const PluginInfo& info = lookup(v, v.options.loc(), v.path);
  ConfigNode resolved = info.resolve(v.options, v.path);
  for (auto& e : resolved.entries()) out.set(e.key, std::move(e.value));
  return out;
}

void FieldDocs<ComponentConfig>::describe(const std::string& path, const ComponentConfig& value, const char* doc,
                                          std::vector<KeyDoc>& out) {
  out.push_back(KeyDoc{path, "component (" + value.family + ")", value.type,
                       std::string(doc) + " [see `dul plugins --family " + value.family + "`]"});
  const PluginFamily* fam = find_family(value.family);
  if (!fam || !value.enabled()) return;
  if (const PluginInfo* info = fam->find(value.type)) {
    for (KeyDoc k : info->schema()) {
      k.path = join_path(path, k.path);
      out.push_back(std::move(k));
    }
  }
}

// ---- lists and maps of components ----------------------------------------------------------------

void Field<ComponentList>::read(const ConfigNode& n, ComponentList& v, const std::string& path) {
  if (n.is_null()) {
    v.items.clear();
    return;
  }
  if (!n.is_sequence()) detail::type_error(n, path, "a list of components");
  std::vector<ComponentConfig> items;
  for (size_t i = 0; i < n.items().size(); ++i) {
    ComponentConfig c(v.family, "");
    Field<ComponentConfig>::read(n.items()[i], c, path + "." + std::to_string(i));
    items.push_back(std::move(c));
  }
  v.items = std::move(items);
}

ConfigNode Field<ComponentList>::write(const ComponentList& v) {
  ConfigNode seq = ConfigNode::sequence();
  for (const auto& c : v.items) seq.push_back(Field<ComponentConfig>::write(c));
  return seq;
}

void Field<ComponentMap>::read(const ConfigNode& n, ComponentMap& v, const std::string& path) {
  if (n.is_null()) {
    v.items.clear();
    return;
  }
  if (!n.is_map()) detail::type_error(n, path, "a mapping of named components");
  std::vector<std::pair<std::string, ComponentConfig>> items;
  for (const auto& e : n.entries()) {
    ComponentConfig c(v.family, e.key, /*can_be_none=*/true);
    Field<ComponentConfig>::read(e.value, c, join_path(path, e.key));
    items.emplace_back(e.key, std::move(c));
  }
  v.items = std::move(items);
}

ConfigNode Field<ComponentMap>::write(const ComponentMap& v) {
  ConfigNode m = ConfigNode::map();
  for (const auto& [name, c] : v.items)
    m.set(name, c.enabled() ? Field<ComponentConfig>::write(c) : ConfigNode::scalar("none"));
  return m;
}

}  // namespace dul
