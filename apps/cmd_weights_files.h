// `weights inspect` and `weights diff`: torch-free (dul-lite runs them); apps/cmd_weights.cc
// adds keys and check in dul-torch.
#pragma once

#include "apps/cmd_weights.h"

namespace dul::apps {

Runner setup_weights_files(CLI::App& sub);

}  // namespace dul::apps
