// The `select-t` command's declaration (apps/command.h); its setup is in apps/cmd_select_t.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kSelectTCommand({"select-t", "sweep the noise step t* on the validation split",
                                                 kRunGroup, ""});

}  // namespace dul::apps
