// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/config/yaml_io.h"

#include <yaml-cpp/yaml.h>

#include <set>
#include <sstream>

#include <fmt/format.h>

#include "core/config/embedded.h"
#include "core/error.h"
#include "core/io/bounded_read.h"

namespace dul {
namespace {

SourceLoc loc_of(const YAML::Mark& mark, const std::string& source) {
  if (mark.line < 0) return SourceLoc{source, 0, 0};
  return SourceLoc{source, mark.line + 1, mark.column + 1};
}

// Aliases make a YAML file a graph: a 300-byte file of nested aliases expands to billions of
// nodes. Configs hold a few thousand, so the expansion stops with an error far above that.
constexpr int64_t kMaxNodes = 1'000'000;
constexpr int kMaxDepth = 200;

struct Budget {
  int64_t nodes = 0;
};

ConfigNode convert(const YAML::Node& node, const std::string& source, Budget& budget, int depth) {
  SourceLoc loc = loc_of(node.Mark(), source);
  if (++budget.nodes > kMaxNodes)
    throw ConfigError(fmt::format(
        "{}: the YAML expands to more than {} nodes (nested aliases?); configs are far smaller", loc.str(), kMaxNodes));
  if (depth > kMaxDepth) throw ConfigError(fmt::format("{}: YAML nested deeper than {} levels", loc.str(), kMaxDepth));
  switch (node.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      return ConfigNode::null(loc);
    case YAML::NodeType::Scalar: {
      // yaml-cpp tags plain scalars "?" and quoted ones "!"; an explicit !!str is a string too.
      const std::string& tag = node.Tag();
      bool quoted = !(tag.empty() || tag == "?");
      return ConfigNode::scalar(node.Scalar(), quoted, loc);
    }
    case YAML::NodeType::Sequence: {
      ConfigNode seq = ConfigNode::sequence(loc);
      for (const auto& item : node) seq.push_back(convert(item, source, budget, depth + 1));
      return seq;
    }
    case YAML::NodeType::Map: {
      ConfigNode map = ConfigNode::map(loc);
      std::set<std::string> seen;
      for (const auto& kv : node) {
        SourceLoc key_loc = loc_of(kv.first.Mark(), source);
        if (!kv.first.IsScalar()) throw ConfigError(key_loc.str() + ": mapping keys must be plain scalars");
        const std::string key = kv.first.Scalar();
        if (!seen.insert(key).second) throw ConfigError(key_loc.str() + ": duplicate key '" + key + "'");
        map.entries().push_back(ConfigNode::Entry{key, key_loc, convert(kv.second, source, budget, depth + 1)});
      }
      return map;
    }
  }
  return ConfigNode::null(loc);
}

bool all_scalars(const ConfigNode& seq) {
  for (const auto& item : seq.items())
    if (!item.is_scalar() && !item.is_null()) return false;
  return true;
}

void emit(YAML::Emitter& out, const ConfigNode& node) {
  switch (node.kind()) {
    case ConfigNode::Kind::Null:
      out << YAML::Null;
      break;
    case ConfigNode::Kind::Scalar:
      if (node.quoted() || node.text().empty())
        out << YAML::DoubleQuoted << node.text();
      else
        out << node.text();
      break;
    case ConfigNode::Kind::Sequence:
      if (node.items().empty() || all_scalars(node)) out << YAML::Flow;
      out << YAML::BeginSeq;
      for (const auto& item : node.items()) emit(out, item);
      out << YAML::EndSeq;
      break;
    case ConfigNode::Kind::Map:
      if (node.entries().empty()) out << YAML::Flow;
      out << YAML::BeginMap;
      for (const auto& e : node.entries()) {
        out << YAML::Key << e.key << YAML::Value;
        emit(out, e.value);
      }
      out << YAML::EndMap;
      break;
  }
}

}  // namespace

ConfigNode parse_yaml(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(loc_of(e.mark, source).str() + ": YAML syntax error: " + e.msg);
  }
  Budget budget;
  ConfigNode node = convert(root, source, budget, 0);
  if (node.is_null()) node = ConfigNode::map(SourceLoc{source, 0, 0});
  return node;
}

ConfigNode load_yaml_file(const std::string& path) {
  if (const char* text = find_embedded(path)) return parse_yaml(text, path);
  std::string text;
  try {
    // Regular files only (a directory is not an empty config, /dev/zero not an endless one).
    text = read_bounded_text(path, kMaxConfigBytes, "config file");
  } catch (const FormatError& e) {
    throw ConfigError(e.what());
  }
  return parse_yaml(text, path);
}

std::string emit_yaml(const ConfigNode& node) {
  YAML::Emitter out;
  out.SetIndent(2);
  emit(out, node);
  std::string s = out.c_str();
  if (!s.empty() && s.back() != '\n') s += '\n';
  return s;
}

}  // namespace dul
