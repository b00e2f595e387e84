// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/config/fields.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace dul {
namespace detail {

void type_error(const ConfigNode& node, const std::string& path, const std::string& expected) {
  throw ConfigError(node.loc().str() + ": " + path + ": expected " + expected + ", found " + node.describe());
}

bool parse_bool(const std::string& t, bool& out) {
  // YAML 1.2 core booleans plus YAML 1.1's yes/no/on/off, which PyYAML users write.
  static const char* truthy[] = {"true", "True", "TRUE", "yes", "Yes", "YES", "on", "On", "ON"};
  static const char* falsy[] = {"false", "False", "FALSE", "no", "No", "NO", "off", "Off", "OFF"};
  for (const char* s : truthy)
    if (t == s) return out = true, true;
  for (const char* s : falsy)
    if (t == s) return out = false, true;
  return false;
}

bool parse_int(const std::string& t, int64_t& out) {
  if (t.empty()) return false;
  size_t i = (t[0] == '-' || t[0] == '+') ? 1 : 0;
  int base = 10;
  if (t.size() > i + 2 && t[i] == '0' && (t[i + 1] == 'x' || t[i + 1] == 'X')) base = 16;
  if (i >= t.size()) return false;
  for (size_t k = i + (base == 16 ? 2 : 0); k < t.size(); ++k) {
    char c = t[k];
    bool ok = base == 10 ? (c >= '0' && c <= '9') : std::isxdigit(static_cast<unsigned char>(c));
    if (!ok) return false;
  }
  errno = 0;
  char* end = nullptr;
  long long v = std::strtoll(t.c_str(), &end, base);
  if (errno == ERANGE || end != t.c_str() + t.size()) return false;
  out = v;
  return true;
}

bool parse_float(const std::string& t, double& out) {
  if (t.empty()) return false;
  const std::string body = (t[0] == '-' || t[0] == '+') ? t.substr(1) : t;
  const double sign = t[0] == '-' ? -1.0 : 1.0;
  if (body == ".inf" || body == ".Inf" || body == ".INF" || body == "inf") return out = sign * INFINITY, true;
  if (t == ".nan" || t == ".NaN" || t == ".NAN" || t == "nan") return out = NAN, true;
  // Digits, at most one dot, an optional exponent: what YAML and Python's float() accept.
  bool digit = false, dot = false, exp = false;
  for (size_t k = 0; k < body.size(); ++k) {
    char c = body[k];
    if (c >= '0' && c <= '9') {
      digit = true;
    } else if (c == '.' && !dot && !exp) {
      dot = true;
    } else if ((c == 'e' || c == 'E') && digit && !exp) {
      exp = true;
      if (k + 1 < body.size() && (body[k + 1] == '-' || body[k + 1] == '+')) ++k;
      if (k + 1 >= body.size()) return false;
    } else {
      return false;
    }
  }
  if (!digit) return false;
  char* end = nullptr;
  out = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size();
}

std::string format_float(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  std::string s = fmt::format("{}", v);  // shortest text that reads back to the same double
  return s;
}

namespace {
size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}
}  // namespace

std::string closest(const std::string& key, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_d = std::max<size_t>(2, key.size() / 3) + 1;
  for (const auto& c : candidates) {
    size_t d = edit_distance(key, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

void unknown_key(const ConfigNode::Entry& e, const std::string& path, const std::vector<std::string>& known) {
  std::string msg = e.key_loc.str() + ": unknown key '" + join_path(path, e.key) + "'";
  std::string guess = closest(e.key, known);
  if (!guess.empty()) msg += " (did you mean '" + guess + "'?)";
  if (known.empty()) {
    msg += "; " + (path.empty() ? std::string("this section") : "'" + path + "'") + " takes no keys";
  } else {
    msg += "; valid keys" + (path.empty() ? std::string(" at the top level") : " in '" + path + "'") + ": ";
    for (size_t i = 0; i < known.size(); ++i) msg += (i ? ", " : "") + known[i];
  }
  throw ConfigError(msg);
}

void option_error(const ConfigNode& map, const std::string& path, const OptionError& e) {
  SourceLoc loc = map.loc();
  if (map.is_map())
    if (const ConfigNode::Entry* entry = map.find_entry(e.field)) loc = entry->value.loc();
  throw ConfigError(loc.str() + ": " + join_path(path, e.field) + ": " + e.reason);
}

}  // namespace detail

std::string inline_yaml(const ConfigNode& node) {
  switch (node.kind()) {
    case ConfigNode::Kind::Null:
      return "null";
    case ConfigNode::Kind::Scalar:
      return node.quoted() ? "\"" + node.text() + "\"" : node.text();
    case ConfigNode::Kind::Sequence: {
      std::string s = "[";
      for (size_t i = 0; i < node.items().size(); ++i) s += (i ? ", " : "") + inline_yaml(node.items()[i]);
      return s + "]";
    }
    case ConfigNode::Kind::Map: {
      std::string s = "{";
      for (size_t i = 0; i < node.entries().size(); ++i)
        s += (i ? ", " : "") + node.entries()[i].key + ": " + inline_yaml(node.entries()[i].value);
      return s + "}";
    }
  }
  return "";
}

}  // namespace dul
