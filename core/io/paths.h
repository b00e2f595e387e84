// Path helpers that never follow symbolic links: output trees mirror input trees by relative
// path, and a link inside an input tree must not send outputs outside the output root.
#pragma once

#include <string>

namespace dul {

// `path` relative to `root`, computed lexically. Throws Error if it is not below `root`.
std::string relative_below(const std::string& path, const std::string& root);

}  // namespace dul
