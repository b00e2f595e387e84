// The `weights` command's declaration (apps/command.h); its setup is in apps/cmd_weights.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kWeightsCommand({"weights", "inspect, compare and check safetensors weight files",
                                                 kInspectGroup, "inspect diff"});

}  // namespace dul::apps
