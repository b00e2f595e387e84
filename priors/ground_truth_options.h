// The options and schemas of priors/ground_truth.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

inline const PluginSchema<NoOptions> kGroundTruthSchema("prior", "ground_truth",
                                                        "the synthetic world's own labels and depth");

}  // namespace dul
