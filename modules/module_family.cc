#include "modules/module_family.h"

namespace dul {

bool takes_preset(const std::string& type) {
  const PluginInfo* info = Registry<ModuleFamily>::instance().find(type);
  if (!info) return false;  // unknown: building it names the type and what there is
  for (const KeyDoc& k : info->schema())
    if (k.path == "preset") return true;
  return false;
}

void set_trainable(torch::nn::Module& m, bool trainable) {
  for (auto& p : m.parameters()) p.set_requires_grad(trainable);
}

}  // namespace dul
