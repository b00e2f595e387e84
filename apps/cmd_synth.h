// The `synth` command's declaration (apps/command.h); its setup is in apps/cmd_synth.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kSynthCommand({"synth",
                                               "generate the procedural cross-view world in a benchmark's layout",
                                               kDataGroup, ""});

}  // namespace dul::apps
