// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/config/loader.h"

#include <algorithm>
#include <cstring>
#include <filesystem>

#include "core/config/embedded.h"
#include "core/config/yaml_io.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

constexpr const char* kBase = "_base_";
constexpr const char* kDelete = "_delete_";

bool is_true(const ConfigNode* n) {
  return n && n->is_scalar() && !n->quoted() && (n->text() == "true" || n->text() == "True" || n->text() == "TRUE");
}

// Removes `_delete_` markers left where there was nothing to replace.
void strip_delete(ConfigNode& node) {
  if (node.is_map()) {
    node.erase(kDelete);
    for (auto& e : node.entries()) strip_delete(e.value);
  } else if (node.is_sequence()) {
    for (auto& item : node.items()) strip_delete(item);
  }
}

std::vector<std::pair<std::string, SourceLoc>> base_paths(const ConfigNode& doc) {
  std::vector<std::pair<std::string, SourceLoc>> out;
  const ConfigNode::Entry* e = doc.find_entry(kBase);
  if (!e) return out;
  auto add = [&](const ConfigNode& n) {
    if (!n.is_scalar() || n.text().empty())
      throw ConfigError(n.loc().str() + ": _base_ must be a path or a list of paths, found " + n.describe());
    out.emplace_back(n.text(), n.loc());
  };
  if (e->value.is_sequence()) {
    for (const auto& item : e->value.items()) add(item);
  } else {
    add(e->value);
  }
  return out;
}

ConfigNode load_recursive(const fs::path& path, std::vector<fs::path>& stack, const SourceLoc& included_from) {
  const bool builtin = path.string().rfind(kBuiltinPrefix, 0) == 0;
  std::error_code ec;
  fs::path canon =
      builtin ? fs::path(kBuiltinPrefix +
                         fs::path(path.string().substr(std::strlen(kBuiltinPrefix))).lexically_normal().string())
              : fs::weakly_canonical(path, ec);
  if (ec) canon = path;
  if (builtin ? find_embedded(canon.string()) == nullptr : !fs::exists(canon)) {
    std::string where = included_from.file.empty() ? "" : included_from.str() + ": ";
    throw ConfigError(where + "config file not found: " + path.string());
  }
  for (const auto& p : stack) {
    if (p == canon) {
      std::string chain;
      for (const auto& q : stack) chain += q.string() + " -> ";
      throw ConfigError(included_from.str() + ": _base_ cycle: " + chain + canon.string());
    }
  }
  stack.push_back(canon);
  ConfigNode doc;
  try {
    doc = load_yaml_file(path.string());
  } catch (const ConfigError& e) {
    if (included_from.file.empty()) throw;
    throw ConfigError(included_from.str() + ": _base_ " + e.what());
  }
  if (!doc.is_map()) throw ConfigError(doc.loc().str() + ": a config file must be a mapping at the top level");

  ConfigNode merged = ConfigNode::map(doc.loc());
  for (const auto& [rel, loc] : base_paths(doc)) {
    // Relative to the including file; a builtin file's bases are builtin too.
    fs::path base =
        fs::path(rel).is_absolute() || rel.rfind(kBuiltinPrefix, 0) == 0 ? fs::path(rel) : path.parent_path() / rel;
    ConfigNode b = load_recursive(base, stack, loc);
    merge_into(merged, b);
  }
  doc.erase(kBase);
  merge_into(merged, doc);
  stack.pop_back();
  return merged;
}

SourceLoc override_loc(const std::string& arg) { return SourceLoc{"command line (" + arg + ")", 0, 0}; }

// Splits "a.b.0.c" at dots.
std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : path) {
    if (c == '.') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  return parts;
}

// A bare identifier such as `logger` (not a number or a bool): a component's shorthand.
bool is_plugin_name(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  if (s == "true" || s == "false" || s == "yes" || s == "no" || s == "on" || s == "off" || s == "null") return false;
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

bool is_index(const std::string& s) {
  return !s.empty() && s.size() < 10 && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

void relocate(ConfigNode& node, const SourceLoc& loc) {
  node.set_loc(loc);
  if (node.is_map()) {
    for (auto& e : node.entries()) {
      e.key_loc = loc;
      relocate(e.value, loc);
    }
  } else if (node.is_sequence()) {
    for (auto& item : node.items()) relocate(item, loc);
  }
}

}  // namespace

void merge_into(ConfigNode& base, const ConfigNode& over) {
  if (!over.is_map() || !base.is_map() || is_true(over.find(kDelete))) {
    base = over;
    strip_delete(base);
    return;
  }
  for (const auto& e : over.entries()) {
    if (e.key == kDelete) continue;
    ConfigNode::Entry* mine = base.find_entry(e.key);
    if (mine && mine->value.is_map() && e.value.is_map()) {
      merge_into(mine->value, e.value);
      mine->key_loc = e.key_loc;
    } else {
      ConfigNode v = e.value;
      strip_delete(v);
      base.set(e.key, std::move(v), e.key_loc);
    }
  }
}

ConfigNode load_config(const std::string& path) {
  std::vector<fs::path> stack;
  ConfigNode root = load_recursive(fs::path(path), stack, SourceLoc{});
  strip_delete(root);
  return root;
}

bool is_override(const std::string& arg) {
  auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0) return false;
  for (size_t i = 0; i < eq; ++i) {
    char c = arg[i];
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-')) return false;
  }
  return true;
}

void apply_overrides(ConfigNode& root, const std::vector<std::string>& overrides) {
  for (const auto& arg : overrides) {
    SourceLoc loc = override_loc(arg);
    if (!is_override(arg)) throw ConfigError(loc.str() + ": expected an override of the form key.path=value");
    const auto eq = arg.find('=');
    const std::string path = arg.substr(0, eq);
    const std::string value_text = arg.substr(eq + 1);
    std::vector<std::string> parts = split_path(path);
    for (const auto& p : parts)
      if (p.empty()) throw ConfigError(loc.str() + ": empty key in path '" + path + "'");

    ConfigNode value = parse_yaml(value_text, loc.file);
    // parse_yaml maps an empty document to {}; an empty value means null here.
    if (value_text.empty()) value = ConfigNode::null();
    relocate(value, loc);

    ConfigNode* cur = &root;
    for (size_t i = 0; i < parts.size(); ++i) {
      const std::string& key = parts[i];
      const bool last = i + 1 == parts.size();
      if (cur->is_sequence() && is_index(key)) {
        size_t idx = std::stoul(key);
        if (idx == cur->items().size()) cur->push_back(ConfigNode::null(loc));  // one past the end appends
        if (idx >= cur->items().size())
          throw ConfigError(loc.str() + ": index " + key + " is out of range for '" + path.substr(0, path.find(key)) +
                            "' (" + std::to_string(cur->items().size()) + " items)");
        if (last) {
          cur->items()[idx] = value;
        } else {
          cur = &cur->items()[idx];
        }
        continue;
      }
      if (!cur->is_map()) {
        if (cur->is_null()) {
          *cur = ConfigNode::map(loc);
        } else if (cur->is_scalar() && !cur->quoted() && is_plugin_name(cur->text())) {
          // A component written as its type (`- logger`) takes keys: it becomes {type: logger}.
          ConfigNode m = ConfigNode::map(cur->loc());
          m.set("type", *cur, cur->loc());
          *cur = m;
        } else {
          throw ConfigError(loc.str() + ": cannot set '" + key + "' inside " + cur->describe() +
                            (cur->loc().file.empty() ? "" : " (" + cur->loc().str() + ")"));
        }
      }
      if (last && key == "_delete_") {
        // `section._delete_=true` empties the section, as `_delete_: true` does in a file.
        if (value.is_scalar() && value.text() == "true") *cur = ConfigNode::map(loc);
      } else if (last) {
        cur->set(key, value, loc);
      } else {
        ConfigNode* next = cur->find(key);
        if (!next) next = &cur->set(key, ConfigNode::map(loc), loc);
        cur = next;
      }
    }
  }
}

}  // namespace dul
