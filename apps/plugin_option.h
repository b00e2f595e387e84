// An option that names a plugin (`--metric NAME`): checked against the family's registered
// plugins when the command line is parsed, so a misspelt name is a usage error (exit 2) that
// lists the choices, as an option out of its range is.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "core/registry/plugin_catalog.h"

namespace dul::apps {

inline CLI::Validator registered_plugin(const std::string& family) {
  return CLI::Validator(
      [family](std::string& name) -> std::string {
        const PluginFamily* f = find_family(family);
        if (f && f->find(name)) return "";
        std::string choices;
        if (f)
          for (const std::string& n : f->names()) choices += (choices.empty() ? "" : ", ") + n;
        return "unknown " + family + " '" + name + "'; registered: " + choices;
      },
      family + " plugin");
}

}  // namespace dul::apps
