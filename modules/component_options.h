// torch-free options
#pragma once

#include <string>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

enum class Preset { Tiny, Sd15 };
inline const EnumTable<Preset>& enum_table(Preset) {
  static const EnumTable<Preset> t = {{"tiny", Preset::Tiny}, {"sd15", Preset::Sd15}};
  return t;
}

// Keys most components have.
struct ComponentCommon {
  Preset preset = Preset::Tiny;
  std::string weights;     // safetensors file to load ("" : initialise)
  bool trainable = false;  // whether its parameters train (the defaults follow the method)
  template <class V>
  void visit(V& v) {
    v("preset", preset, "tiny (tests, demo) or sd15 (the real shapes)");
    v("weights", weights, "safetensors file to load; empty initialises the weights");
    v("trainable", trainable, "train this component's parameters");
  }
};

}  // namespace dul
