// The `train` command's declaration (apps/command.h); its setup is in apps/cmd_train.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kTrainCommand({"train", "train a model from a YAML experiment config", kRunGroup, ""});

}  // namespace dul::apps
