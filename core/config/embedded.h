// Config files compiled into the binary (every YAML under configs/), addressed as
// "builtin:configs/...". The loader reads them like files, `_base_` included, so the embedded
// demo runs from any folder and `dul config builtin:configs/base.yaml` always works.
#pragma once

#include <string>
#include <vector>

namespace dul {

struct EmbeddedFile {
  const char* path;  // relative to the source tree, e.g. "configs/base.yaml"
  const char* text;
};

const std::vector<EmbeddedFile>& embedded_configs();

constexpr const char* kBuiltinPrefix = "builtin:";

// The text of "builtin:<path>" (path normalised), or nullptr.
const char* find_embedded(const std::string& path);

}  // namespace dul
