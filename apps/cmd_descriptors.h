// The `descriptors` command's declaration (apps/command.h); its setup is in apps/cmd_descriptors.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kDescriptorsCommand({"descriptors", "write query and gallery descriptors to .npy files",
                                                     kRunGroup, ""});

}  // namespace dul::apps
