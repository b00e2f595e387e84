// The `demo` command's declaration (apps/command.h); its setup is in apps/cmd_demo.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kDemoCommand({"demo", "run the whole method end to end on the embedded synthetic world",
                                              kRunGroup, ""});

}  // namespace dul::apps
