// The `export` command's declaration (apps/command.h); its setup is in apps/cmd_export.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kExportCommand(
    {"export", "write an inference bundle (weights, config, key layout) from a checkpoint", kRunGroup, ""});

}  // namespace dul::apps
