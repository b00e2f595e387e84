// The `eval` command's declaration (apps/command.h); its setup is in apps/cmd_eval.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kEvalCommand({"eval", "extract descriptors with a checkpoint and score a benchmark",
                                              kRunGroup, ""});

}  // namespace dul::apps
