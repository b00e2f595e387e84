// The options and schemas of datasets/university1652.cc's plugins: torch-free, so dul-lite knows
// them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "datasets/cross_view_options.h"

namespace dul {

struct University1652Options : CrossViewOptions {};

inline const PluginSchema<University1652Options> kUniversity1652Schema(
    "dataset", "university1652", "University-1652 in its official folder layout (drone and satellite views)");

}  // namespace dul
