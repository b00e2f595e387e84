// The `eval-descriptors` command's declaration (apps/command.h); its setup is in apps/cmd_eval_descriptors.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kEvalDescriptorsCommand({"eval-descriptors",
                                                         "score descriptor files with the benchmarks' official metrics",
                                                         kRunGroup, ""});

}  // namespace dul::apps
