// The `plugins` command's declaration (apps/command.h); its setup is in apps/cmd_plugins.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kPluginsCommand({"plugins", "list the registered plugins of every family",
                                                 kInspectGroup, "*"});

}  // namespace dul::apps
