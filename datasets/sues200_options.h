// The options and schemas of datasets/sues200.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "datasets/cross_view_options.h"

namespace dul {

struct Sues200Options : CrossViewOptions {
  std::vector<int> altitudes{150, 200, 250, 300};
  template <class V>
  void visit(V& v) {
    CrossViewOptions::visit(v);
    v("altitudes", altitudes, "altitude folders to use (150, 200, 250, 300)");
  }
  void validate() const {
    CrossViewOptions::validate();
    require(!altitudes.empty(), "altitudes", "must name at least one altitude");
  }
};

inline const PluginSchema<Sues200Options> kSues200Schema(
    "dataset", "sues200", "SUES-200 in its official split layout, evaluated per altitude");

}  // namespace dul
