// A YAML document tree that remembers where every node and key came from (file, line, column),
// so that config errors can name the place even after `_base_` merging and overrides.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace dul {

struct SourceLoc {
  std::string file;  // a path, or a description such as "command line (a.b=1)"
  int line = 0;      // 1-based; 0 when not applicable
  int column = 0;    // 1-based; 0 when not applicable

  // "file:line:column", "file:line" or "file".
  std::string str() const;
};

class ConfigNode {
 public:
  enum class Kind { Null, Scalar, Sequence, Map };
  struct Entry;

  ConfigNode() = default;
  static ConfigNode null(SourceLoc loc = {});
  static ConfigNode scalar(std::string text, bool quoted = false, SourceLoc loc = {});
  static ConfigNode sequence(SourceLoc loc = {});
  static ConfigNode map(SourceLoc loc = {});

  Kind kind() const { return kind_; }
  bool is_null() const { return kind_ == Kind::Null; }
  bool is_scalar() const { return kind_ == Kind::Scalar; }
  bool is_sequence() const { return kind_ == Kind::Sequence; }
  bool is_map() const { return kind_ == Kind::Map; }
  const SourceLoc& loc() const { return loc_; }
  void set_loc(SourceLoc loc) { loc_ = std::move(loc); }

  // Scalars: the text as written, and whether it was quoted (quoted text is always a string).
  const std::string& text() const { return text_; }
  bool quoted() const { return quoted_; }

  // Sequences.
  const std::vector<ConfigNode>& items() const { return items_; }
  std::vector<ConfigNode>& items() { return items_; }
  // Defined below Entry: under C++20 (a LibTorch 2.x wheel's headers ask for it) the vector's
  // constexpr members are instantiated here, where Entry is still incomplete.
  void push_back(ConfigNode item);

  // Maps keep insertion order.
  const std::vector<Entry>& entries() const { return entries_; }
  std::vector<Entry>& entries() { return entries_; }
  const Entry* find_entry(const std::string& key) const;
  Entry* find_entry(const std::string& key);
  const ConfigNode* find(const std::string& key) const;
  ConfigNode* find(const std::string& key);
  bool has(const std::string& key) const { return find_entry(key) != nullptr; }
  // Inserts or replaces; returns the stored value.
  ConfigNode& set(const std::string& key, ConfigNode value, SourceLoc key_loc = {});
  bool erase(const std::string& key);

  // Short human description of the node's type and value, for error messages.
  std::string describe() const;

 private:
  Kind kind_ = Kind::Null;
  SourceLoc loc_;
  std::string text_;
  bool quoted_ = false;
  std::vector<ConfigNode> items_;
  std::vector<Entry> entries_;
};

struct ConfigNode::Entry {
  std::string key;
  SourceLoc key_loc;
  ConfigNode value;
};

inline void ConfigNode::push_back(ConfigNode item) { items_.push_back(std::move(item)); }

// "a.b" + "c" -> "a.b.c"; an empty prefix gives just the key.
std::string join_path(const std::string& prefix, const std::string& key);

}  // namespace dul
