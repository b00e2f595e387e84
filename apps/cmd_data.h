// The `data` command's declaration (apps/command.h); its setup is in apps/cmd_data.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kDataCommand({"data",
                                              "check a dataset tree: counts per split, view and altitude; bad files",
                                              kDataGroup, "check"});

}  // namespace dul::apps
