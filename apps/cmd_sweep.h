// The `sweep` command's declaration (apps/command.h); its setup is in apps/cmd_sweep.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kSweepCommand({"sweep", "run and tabulate a set of experiment variants (ablations)",
                                               kRunGroup, ""});

}  // namespace dul::apps
