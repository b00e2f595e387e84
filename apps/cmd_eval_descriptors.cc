// dul eval-descriptors: metrics from descriptor files (being built).
#include <CLI/CLI.hpp>

#include "apps/command.h"

namespace dul::apps {

Runner setup_eval_descriptors(CLI::App& sub) { return setup_not_implemented(sub); }

}  // namespace dul::apps
