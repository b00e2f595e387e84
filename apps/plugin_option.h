// An option that names a plugin (`--metric NAME`): checked against the family's registered
// plugins when the command line is parsed, so a misspelt name is a usage error (exit 2) that
// lists the choices, as an option out of its range is.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "core/error.h"
#include "core/registry/plugin_catalog.h"

namespace dul::apps {

inline CLI::Validator registered_plugin(const std::string& family) {
  return CLI::Validator(
      [family](std::string& name) -> std::string {
        const PluginFamily* f = family_or_throw(family);
        if (f->find(name)) return "";
        try {
          f->unknown(name, "");  // the catalog's message: a guess and the registered names
        } catch (const RegistryError& e) {
          return e.what();
        }
        return "";
      },
      family + " plugin");
}

}  // namespace dul::apps
