// A config section that selects a plugin: `type: NAME` plus that plugin's own keys.
//
//   optim: {type: adamw, lr: 1e-4}      # or the shorthand `optim: adamw`
//
// Reading checks the type against the family's registry (an unknown one lists what exists) and
// the remaining keys against that plugin's schema, so every key of a run is validated before
// anything is built.
#pragma once

#include <string>
#include <vector>

#include "core/config/fields.h"

namespace dul {

struct ComponentConfig {
  std::string family;                      // registry family, fixed by the struct that declares the field
  std::string type;                        // plugin name; "none" disables an optional component
  ConfigNode options = ConfigNode::map();  // the plugin's keys, as written (with locations)
  bool optional = false;                   // whether "none" is allowed
  std::string path;                        // dotted path where it was read, for errors

  ComponentConfig() = default;
  ComponentConfig(std::string fam, std::string default_type, bool can_be_none = false)
      : family(std::move(fam)), type(std::move(default_type)), optional(can_be_none) {}
  bool enabled() const { return !type.empty() && type != "none"; }
};

template <>
struct Field<ComponentConfig> {
  static std::string type_name() { return "component"; }
  static void read(const ConfigNode& n, ComponentConfig& v, const std::string& path);
  static ConfigNode write(const ComponentConfig& v);
};

template <>
struct FieldDocs<ComponentConfig> {
  static void describe(const std::string& path, const ComponentConfig& value, const char* doc,
                       std::vector<KeyDoc>& out);
};

}  // namespace dul

namespace dul {

// A list of components of one family (e.g. hooks).
struct ComponentList {
  std::string family;
  std::vector<ComponentConfig> items;
  ComponentList() = default;
  explicit ComponentList(std::string fam) : family(std::move(fam)) {}
};

// Named components of one family (e.g. loss terms); `type` defaults to the name, and a name
// mapped to `none` is switched off:  losses: {swt: {levels: 3}, perceptual: none}
struct ComponentMap {
  std::string family;
  std::vector<std::pair<std::string, ComponentConfig>> items;  // in file order
  ComponentMap() = default;
  explicit ComponentMap(std::string fam) : family(std::move(fam)) {}
};

template <>
struct Field<ComponentList> {
  static std::string type_name() { return "list of components"; }
  static void read(const ConfigNode& n, ComponentList& v, const std::string& path);
  static ConfigNode write(const ComponentList& v);
};

template <>
struct Field<ComponentMap> {
  static std::string type_name() { return "mapping of components"; }
  static void read(const ConfigNode& n, ComponentMap& v, const std::string& path);
  static ConfigNode write(const ComponentMap& v);
};

}  // namespace dul
