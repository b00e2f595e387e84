#include "modules/component_keys.h"

#include <set>
#include <vector>

#include "core/config/yaml_io.h"
#include "core/registry/build_context.h"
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

// The module plugin that provides `need`; "" when none does. Two are an error: which one a
// component alone should take is the model config's choice.
std::string provider_of(const ProvisionId& need) {
  const auto& registry = Registry<ModuleFamily>::instance();
  std::vector<std::string> found;
  for (const std::string& n : registry.names())
    for (const ProvisionId& p : registry.get(n).wiring.provides)
      if (p.type == need.type) found.push_back(n);
  if (found.size() > 1) {
    std::string all;
    for (const auto& f : found) all += (all.empty() ? "" : ", ") + f;
    throw RegistryError(std::string(need.what) + " is provided by several module plugins (" + all +
                        "): build the component inside a model config instead");
  }
  return found.empty() ? "" : found.front();
}

// `name` after what it needs, each provider before its dependants.
void build_with_providers(const std::string& name, Preset preset, BuildContext& ctx, std::set<std::string>& built,
                          std::vector<std::string>& path, std::shared_ptr<torch::nn::Module>* out) {
  for (const std::string& p : path)
    if (p == name) throw RegistryError("module '" + name + "' needs, through its providers, what it provides itself");
  path.push_back(name);
  for (const ProvisionId& need : Registry<ModuleFamily>::instance().get(name).wiring.needs) {
    const std::string provider = provider_of(need);
    if (provider.empty() || built.count(provider)) continue;
    build_with_providers(provider, preset, ctx, built, path, nullptr);
  }
  path.pop_back();
  auto m = build(name, preset, ctx);
  built.insert(name);
  if (out) *out = m;
}

}  // namespace

std::shared_ptr<torch::nn::Module> build_component_alone(const std::string& name, Preset preset) {
  BuildContext ctx;
  std::set<std::string> built;
  std::vector<std::string> path;
  std::shared_ptr<torch::nn::Module> m;
  build_with_providers(name, preset, ctx, built, path, &m);
  return m;
}

NamedTensors component_tensors(const std::string& name, const torch::nn::Module& m) {
  if (const auto* lora = dynamic_cast<const LoraRole*>(&m)) return lora->adapter_state();
  return state_dict(m);
}

}  // namespace dul
