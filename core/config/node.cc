// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/config/node.h"

#include <algorithm>

namespace dul {

std::string SourceLoc::str() const {
  if (line <= 0) return file;
  if (column <= 0) return file + ":" + std::to_string(line);
  return file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

ConfigNode ConfigNode::null(SourceLoc loc) {
  ConfigNode n;
  n.loc_ = std::move(loc);
  return n;
}

ConfigNode ConfigNode::scalar(std::string text, bool quoted, SourceLoc loc) {
  ConfigNode n;
  n.kind_ = Kind::Scalar;
  n.text_ = std::move(text);
  n.quoted_ = quoted;
  n.loc_ = std::move(loc);
  return n;
}

ConfigNode ConfigNode::sequence(SourceLoc loc) {
  ConfigNode n;
  n.kind_ = Kind::Sequence;
  n.loc_ = std::move(loc);
  return n;
}

ConfigNode ConfigNode::map(SourceLoc loc) {
  ConfigNode n;
  n.kind_ = Kind::Map;
  n.loc_ = std::move(loc);
  return n;
}

const ConfigNode::Entry* ConfigNode::find_entry(const std::string& key) const {
  auto it = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.key == key; });
  return it == entries_.end() ? nullptr : &*it;
}

ConfigNode::Entry* ConfigNode::find_entry(const std::string& key) {
  auto it = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.key == key; });
  return it == entries_.end() ? nullptr : &*it;
}

const ConfigNode* ConfigNode::find(const std::string& key) const {
  const Entry* e = find_entry(key);
  return e ? &e->value : nullptr;
}

ConfigNode* ConfigNode::find(const std::string& key) {
  Entry* e = find_entry(key);
  return e ? &e->value : nullptr;
}

ConfigNode& ConfigNode::set(const std::string& key, ConfigNode value, SourceLoc key_loc) {
  kind_ = Kind::Map;
  if (Entry* e = find_entry(key)) {
    e->value = std::move(value);
    if (!key_loc.file.empty()) e->key_loc = std::move(key_loc);
    return e->value;
  }
  entries_.push_back(Entry{key, std::move(key_loc), std::move(value)});
  return entries_.back().value;
}

bool ConfigNode::erase(const std::string& key) {
  auto it = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.key == key; });
  if (it == entries_.end()) return false;
  entries_.erase(it);
  return true;
}

std::string ConfigNode::describe() const {
  switch (kind_) {
    case Kind::Null:
      return "null";
    case Kind::Scalar:
      return quoted_ ? "the string \"" + text_ + "\"" : "'" + text_ + "'";
    case Kind::Sequence:
      return "a list of " + std::to_string(items_.size()) + " items";
    case Kind::Map:
      return "a mapping";
  }
  return "?";
}

std::string join_path(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

}  // namespace dul
