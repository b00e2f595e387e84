// The `render` and `render-dataset` commands' declarations (apps/command.h); their setups are in
// apps/cmd_render.cc.
#pragma once

#include "apps/command.h"

namespace dul::apps {

inline const CommandDeclaration kRenderCommand({"render",
                                                "render the pseudo-satellite orthophoto (visual prompt) of one place",
                                                kDataGroup, ""});
inline const CommandDeclaration kRenderDatasetCommand({"render-dataset",
                                                       "render the visual prompts of a whole benchmark", kDataGroup,
                                                       ""});

}  // namespace dul::apps
