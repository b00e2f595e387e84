// The `config` command's declaration (apps/command.h); its setup is in apps/cmd_config.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kConfigCommand({"config", "print a fully resolved config, or a component's schema",
                                                kInspectGroup, "*"});

}  // namespace dul::apps
