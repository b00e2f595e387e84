// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/config/embedded.h"

#include <filesystem>

namespace dul {

const char* find_embedded(const std::string& path) {
  const std::string prefix = kBuiltinPrefix;
  if (path.rfind(prefix, 0) != 0) return nullptr;
  const std::string rel = std::filesystem::path(path.substr(prefix.size())).lexically_normal().string();
  for (const auto& f : embedded_configs())
    if (rel == f.path) return f.text;
  return nullptr;
}

}  // namespace dul
