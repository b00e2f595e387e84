// YAML text <-> ConfigNode, keeping file/line/column of every node (yaml-cpp does the parsing).
#pragma once

#include <string>

#include "core/config/node.h"

namespace dul {

// Parses one YAML document. `source` names it in errors (a path, or "command line").
// Throws ConfigError for syntax errors, duplicate keys and non-scalar keys.
ConfigNode parse_yaml(const std::string& text, const std::string& source);

// Reads and parses a file; a missing or unreadable file is a ConfigError naming it.
ConfigNode load_yaml_file(const std::string& path);

// Block-style YAML; lists of scalars are written in flow style.
std::string emit_yaml(const ConfigNode& node);

}  // namespace dul
