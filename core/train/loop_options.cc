#include "core/train/loop_options.h"

namespace dul {}  // namespace dul
