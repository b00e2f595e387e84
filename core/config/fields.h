// Typed, strict options from ConfigNodes.
//
// An options struct declares each key once, in a visit() method, with its in-class default and
// a one-line doc; the same visit() reads YAML strictly, writes the resolved YAML back and
// describes the schema:
//
//   struct AdamWOptions {
//     double lr = 1e-4;            // (the default lives here)
//     double weight_decay = 1e-2;
//     template <class V> void visit(V& v) {
//       v("lr", lr, "learning rate");
//       v("weight_decay", weight_decay, "decoupled weight decay");
//     }
//     void validate() const { require(lr > 0, "lr", "must be > 0, got {}", lr); }  // optional
//   };
//
// Reading rejects unknown keys (with "did you mean"), wrong types (naming what was expected and
// what was found) and values validate() refuses, each with file:line:column.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/config/node.h"
#include "core/error.h"

namespace dul {

// One documented key of a schema.
struct KeyDoc {
  std::string path;           // dotted, relative to the component
  std::string type;           // "float", "int", "list of string", "section", ...
  std::string default_value;  // inline YAML
  std::string doc;
};

// Throws OptionError naming `field` when `cond` is false; for validate() methods.
template <class... Args>
void require(bool cond, const char* field, fmt::format_string<Args...> msg, Args&&... args) {
  if (!cond) throw OptionError(field, fmt::format(msg, std::forward<Args>(args)...));
}

// Enum keys: provide `const EnumTable<E>& enum_table(E)` next to the enum (found by ADL).
template <class E>
using EnumTable = std::vector<std::pair<const char*, E>>;

namespace detail {
struct ProbeVisitor {
  template <class... A>
  void operator()(A&&...) {}
};
template <class T, class = void>
struct has_visit : std::false_type {};
template <class T>
struct has_visit<T, std::void_t<decltype(std::declval<T&>().visit(std::declval<ProbeVisitor&>()))>> : std::true_type {};
template <class T, class = void>
struct has_validate : std::false_type {};
template <class T>
struct has_validate<T, std::void_t<decltype(std::declval<const T&>().validate())>> : std::true_type {};
template <class T, class = void>
struct has_enum_table : std::false_type {};
template <class T>
struct has_enum_table<T, std::void_t<decltype(enum_table(std::declval<T>()))>> : std::true_type {};

[[noreturn]] void type_error(const ConfigNode& node, const std::string& path, const std::string& expected);
bool parse_bool(const std::string& text, bool& out);
bool parse_int(const std::string& text, int64_t& out);
bool parse_float(const std::string& text, double& out);
std::string format_float(double v);
// Suggests the closest of `candidates` to `key` (edit distance), or "".
std::string closest(const std::string& key, const std::vector<std::string>& candidates);
[[noreturn]] void unknown_key(const ConfigNode::Entry& e, const std::string& path,
                              const std::vector<std::string>& known);
[[noreturn]] void option_error(const ConfigNode& map, const std::string& path, const OptionError& e);
}  // namespace detail

template <class T>
inline constexpr bool is_options_v = detail::has_visit<T>::value;

// Field<T>: reading, writing and naming one value type. Specialised below.
template <class T, class = void>
struct Field;

template <class T>
void read_options(const ConfigNode& node, T& out, const std::string& path);
template <class T>
ConfigNode write_options(T opts);
template <class T>
std::vector<KeyDoc> describe_options(const std::string& prefix = "");

template <>
struct Field<bool> {
  static std::string type_name() { return "bool"; }
  static void read(const ConfigNode& n, bool& v, const std::string& path) {
    if (!n.is_scalar() || n.quoted() || !detail::parse_bool(n.text(), v))
      detail::type_error(n, path, "a bool (true or false)");
  }
  static ConfigNode write(const bool& v) { return ConfigNode::scalar(v ? "true" : "false"); }
};

template <class T>
struct Field<T, std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>>> {
  static std::string type_name() { return "int"; }
  static void read(const ConfigNode& n, T& v, const std::string& path) {
    int64_t x = 0;
    if (!n.is_scalar() || n.quoted() || !detail::parse_int(n.text(), x)) detail::type_error(n, path, "an integer");
    static_assert(sizeof(T) < sizeof(int64_t) || std::is_signed_v<T>, "use int64_t, not uint64_t");
    if constexpr (!std::is_same_v<T, int64_t>) {
      if (x < static_cast<int64_t>(std::numeric_limits<T>::min()) ||
          x > static_cast<int64_t>(std::numeric_limits<T>::max()))
        detail::type_error(n, path,
                           "an integer in [" + std::to_string(std::numeric_limits<T>::min()) + ", " +
                               std::to_string(std::numeric_limits<T>::max()) + "]");
    }
    v = static_cast<T>(x);
  }
  static ConfigNode write(const T& v) { return ConfigNode::scalar(std::to_string(v)); }
};

template <class T>
struct Field<T, std::enable_if_t<std::is_floating_point_v<T>>> {
  static std::string type_name() { return "float"; }
  static void read(const ConfigNode& n, T& v, const std::string& path) {
    double x = 0;
    // No option means anything by inf or nan: they are typos or overflow (e.g. 1e999), so rejected here.
    if (!n.is_scalar() || n.quoted() || !detail::parse_float(n.text(), x) || !std::isfinite(x))
      detail::type_error(n, path, "a finite number");
    v = static_cast<T>(x);
  }
  static ConfigNode write(const T& v) { return ConfigNode::scalar(detail::format_float(v)); }
};

template <>
struct Field<std::string> {
  static std::string type_name() { return "string"; }
  static void read(const ConfigNode& n, std::string& v, const std::string& path) {
    if (n.is_null()) {
      v.clear();  // `key:` with no value means "none" for string keys
      return;
    }
    if (!n.is_scalar()) detail::type_error(n, path, "a string");
    v = n.text();
  }
  static ConfigNode write(const std::string& v) {
    // Quote text that YAML would read as another type, so the output reads back the same.
    bool b;
    int64_t i;
    double d;
    bool ambiguous = v.empty() || v == "~" || v == "null" || detail::parse_bool(v, b) || detail::parse_int(v, i) ||
                     detail::parse_float(v, d);
    return ConfigNode::scalar(v, ambiguous);
  }
};

template <class E>
struct Field<E, std::enable_if_t<std::is_enum_v<E> && detail::has_enum_table<E>::value>> {
  static std::string type_name() {
    std::string s = "one of";
    for (const auto& [name, value] : enum_table(E{})) s += std::string(" ") + name;
    return s;
  }
  static void read(const ConfigNode& n, E& v, const std::string& path) {
    if (!n.is_scalar()) detail::type_error(n, path, type_name());
    for (const auto& [name, value] : enum_table(E{})) {
      if (n.text() == name) {
        v = value;
        return;
      }
    }
    detail::type_error(n, path, type_name());
  }
  static ConfigNode write(const E& v) {
    for (const auto& [name, value] : enum_table(E{}))
      if (value == v) return ConfigNode::scalar(name);
    return ConfigNode::null();
  }
};

template <class T>
struct Field<std::vector<T>> {
  static std::string type_name() { return "list of " + Field<T>::type_name(); }
  static void read(const ConfigNode& n, std::vector<T>& v, const std::string& path) {
    if (!n.is_sequence()) detail::type_error(n, path, type_name());
    std::vector<T> out(n.items().size());
    for (size_t i = 0; i < out.size(); ++i) Field<T>::read(n.items()[i], out[i], path + "." + std::to_string(i));
    v = std::move(out);
  }
  static ConfigNode write(const std::vector<T>& v) {
    ConfigNode seq = ConfigNode::sequence();
    for (const auto& x : v) seq.push_back(Field<T>::write(x));
    return seq;
  }
};

template <class T, size_t N>
struct Field<std::array<T, N>> {
  static std::string type_name() { return "list of " + std::to_string(N) + " " + Field<T>::type_name(); }
  static void read(const ConfigNode& n, std::array<T, N>& v, const std::string& path) {
    if (!n.is_sequence() || n.items().size() != N) detail::type_error(n, path, type_name());
    for (size_t i = 0; i < N; ++i) Field<T>::read(n.items()[i], v[i], path + "." + std::to_string(i));
  }
  static ConfigNode write(const std::array<T, N>& v) {
    ConfigNode seq = ConfigNode::sequence();
    for (const auto& x : v) seq.push_back(Field<T>::write(x));
    return seq;
  }
};

template <class T>
struct Field<std::optional<T>> {
  static std::string type_name() { return Field<T>::type_name() + " or null"; }
  static void read(const ConfigNode& n, std::optional<T>& v, const std::string& path) {
    if (n.is_null()) {
      v.reset();
      return;
    }
    T x{};
    Field<T>::read(n, x, path);
    v = std::move(x);
  }
  static ConfigNode write(const std::optional<T>& v) { return v ? Field<T>::write(*v) : ConfigNode::null(); }
};

template <class T>
struct Field<std::map<std::string, T>> {
  static std::string type_name() { return "mapping of " + Field<T>::type_name(); }
  static void read(const ConfigNode& n, std::map<std::string, T>& v, const std::string& path) {
    if (n.is_null()) {
      v.clear();
      return;
    }
    if (!n.is_map()) detail::type_error(n, path, type_name());
    std::map<std::string, T> out;
    for (const auto& e : n.entries()) Field<T>::read(e.value, out[e.key], join_path(path, e.key));
    v = std::move(out);
  }
  static ConfigNode write(const std::map<std::string, T>& v) {
    ConfigNode m = ConfigNode::map();
    for (const auto& [k, x] : v) m.set(k, Field<T>::write(x));
    return m;
  }
};

// Nested options structs are sections.
template <class T>
struct Field<T, std::enable_if_t<is_options_v<T>>> {
  static std::string type_name() { return "section"; }
  static void read(const ConfigNode& n, T& v, const std::string& path) { read_options(n, v, path); }
  static ConfigNode write(const T& v) { return write_options(v); }
};

// ---- visitors --------------------------------------------------------------------------------

class OptionReader {
 public:
  OptionReader(const ConfigNode& map, std::string path) : map_(map), path_(std::move(path)) {}
  template <class T>
  void operator()(const char* key, T& value, const char* /*doc*/) {
    known_.emplace_back(key);
    if (const ConfigNode* n = map_.find(key)) Field<T>::read(*n, value, join_path(path_, key));
  }
  // Throws for the first key (in file order) that no visit() call named.
  void finish() const {
    for (const auto& e : map_.entries())
      if (std::find(known_.begin(), known_.end(), e.key) == known_.end()) detail::unknown_key(e, path_, known_);
  }

 private:
  const ConfigNode& map_;
  std::string path_;
  std::vector<std::string> known_;
};

class OptionWriter {
 public:
  template <class T>
  void operator()(const char* key, T& value, const char* /*doc*/) {
    out_.set(key, Field<T>::write(value));
  }
  ConfigNode take() { return std::move(out_); }

 private:
  ConfigNode out_ = ConfigNode::map();
};

// Inline YAML of a small node (defaults in schema listings).
std::string inline_yaml(const ConfigNode& node);

class OptionDescriber {
 public:
  explicit OptionDescriber(std::string prefix) : prefix_(std::move(prefix)) {}
  template <class T>
  void operator()(const char* key, T& value, const char* doc);
  std::vector<KeyDoc> take() { return std::move(docs_); }

 private:
  std::string prefix_;
  std::vector<KeyDoc> docs_;
};

// Types with a custom description (components) specialise this to append their own rows.
template <class T, class = void>
struct FieldDocs {
  static void describe(const std::string& path, const T& value, const char* doc, std::vector<KeyDoc>& out) {
    if constexpr (is_options_v<T>) {
      out.push_back(KeyDoc{path, "section", "", doc});
      auto sub = describe_options<T>(path);
      out.insert(out.end(), sub.begin(), sub.end());
    } else {
      out.push_back(KeyDoc{path, Field<T>::type_name(), inline_yaml(Field<T>::write(value)), doc});
    }
  }
};

template <class T>
void OptionDescriber::operator()(const char* key, T& value, const char* doc) {
  FieldDocs<T>::describe(join_path(prefix_, key), value, doc, docs_);
}

// ---- entry points ----------------------------------------------------------------------------

template <class T>
void read_options(const ConfigNode& node, T& out, const std::string& path) {
  if (node.is_null()) {
    // `section:` with nothing under it: all defaults.
  } else if (!node.is_map()) {
    detail::type_error(node, path, "a mapping (section)");
  } else {
    OptionReader reader(node, path);
    out.visit(reader);
    reader.finish();
  }
  if constexpr (detail::has_validate<T>::value) {
    try {
      out.validate();
    } catch (const OptionError& e) {
      detail::option_error(node, path, e);
    }
  }
}

template <class T>
ConfigNode write_options(T opts) {
  OptionWriter w;
  opts.visit(w);
  return w.take();
}

template <class T>
std::vector<KeyDoc> describe_options(const std::string& prefix) {
  T defaults{};
  OptionDescriber d(prefix);
  defaults.visit(d);
  return d.take();
}

// Convenience: options from a node with defaults for absent keys.
template <class T>
T parse_options(const ConfigNode& node, const std::string& path) {
  T out{};
  read_options(node, out, path);
  return out;
}

}  // namespace dul
