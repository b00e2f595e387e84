// The `priors` command's declaration (apps/command.h); its setup is in apps/cmd_priors.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kPriorsCommand({"priors", "compute edge, semantic and depth priors for UAV images",
                                                kDataGroup, ""});

}  // namespace dul::apps
