#include "modules/component_keys.h"

#include "core/build_context.h"
#include "core/config/yaml_io.h"
#include "modules/roles.h"
#include "modules/weights.h"

namespace dul {

namespace {
std::shared_ptr<torch::nn::Module> build(const std::string& name, Preset preset, BuildContext& ctx) {
  ConfigNode node = ConfigNode::map();
  if (takes_preset(name)) node.set("preset", Field<Preset>::write(preset));
  ComponentConfig spec("module", name);
  Field<ComponentConfig>::read(node, spec, name);
  return build_component<ModuleFamily>(spec, ctx);
}
}  // namespace

std::shared_ptr<torch::nn::Module> build_component_alone(const std::string& name, Preset preset) {
  BuildContext ctx;
  if (name == "pixel_decoder" || name == "lora") {
    build("vae", preset, ctx);
    build("controlnet", preset, ctx);
  }
  if (name == "projector") {
    build("controlnet", preset, ctx);
    build("prompt_encoder", preset, ctx);
  }
  return build(name, preset, ctx);
}

NamedTensors component_tensors(const std::string& name, const torch::nn::Module& m) {
  if (const auto* lora = dynamic_cast<const LoraRole*>(&m)) return lora->adapter_state();
  return state_dict(m);
}

}  // namespace dul
