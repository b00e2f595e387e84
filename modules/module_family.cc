#include "modules/module_family.h"

namespace dul {

const EnumTable<Preset>& enum_table(Preset) {
  static const EnumTable<Preset> t = {{"tiny", Preset::Tiny}, {"sd15", Preset::Sd15}};
  return t;
}

void set_trainable(torch::nn::Module& m, bool trainable) {
  for (auto& p : m.parameters()) p.set_requires_grad(trainable);
}

}  // namespace dul
