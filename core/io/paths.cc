// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/io/paths.h"

#include <filesystem>

#include "core/error.h"

namespace fs = std::filesystem;

namespace dul {

std::string relative_below(const std::string& path, const std::string& root) {
  const fs::path p = fs::absolute(path).lexically_normal(), r = fs::absolute(root).lexically_normal();
  const fs::path rel = p.lexically_relative(r);
  if (rel.empty() || rel.is_absolute() || *rel.begin() == "..") throw Error(path + ": not inside " + root);
  return rel.string();
}

}  // namespace dul
