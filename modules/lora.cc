#include "modules/lora.h"
#include "core/registry/build_context.h"
#include "modules/lora_options.h"

#include <map>

#include <torch/torch.h>

#include "core/error.h"
#include "core/runtime/log.h"
#include "modules/provisions.h"

namespace dul {

namespace {
constexpr const char* kPeftPrefix = "base_model.model.";

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0 &&
         (s.size() == suffix.size() || s[s.size() - suffix.size() - 1] == '.');
}
}  // namespace

LoraAdapterImpl::LoraAdapterImpl(std::shared_ptr<torch::nn::Module> target, const std::vector<std::string>& targets,
                                 const LoraSpec& spec)
    : target_(std::move(target)), spec_(spec) {
  for (const auto& item : target_->named_modules("", /*include_self=*/false)) {
    auto* layer = dynamic_cast<LoraCapable*>(item.value().get());
    if (!layer) continue;
    for (const auto& t : targets) {
      if (!ends_with(item.key(), t)) continue;
      layer->enable_lora(spec);
      names_.push_back(item.key());
      layers_.push_back(layer);
      break;
    }
  }
  if (names_.empty()) throw ConfigError("lora: no layer of the model matches the targets");
  for (auto& p : adapter_parameters()) p.set_requires_grad(true);
}

std::vector<torch::Tensor> LoraAdapterImpl::adapter_parameters() const {
  std::vector<torch::Tensor> out;
  for (const auto& p : target_->named_parameters())
    if (p.key().find(".lora_A.") != std::string::npos || p.key().find(".lora_B.") != std::string::npos)
      out.push_back(p.value());
  return out;
}

NamedTensors LoraAdapterImpl::adapter_state() const {
  NamedTensors out;
  for (const auto& p : target_->named_parameters())
    if (p.key().find(".lora_A.") != std::string::npos || p.key().find(".lora_B.") != std::string::npos)
      out.emplace_back(kPeftPrefix + p.key(), p.value());
  return out;
}

void LoraAdapterImpl::save_adapter(const std::string& path) const {
  save_safetensors(path, adapter_state(), {{"format", "peft"}, {"producer", "dul"}});
}

void LoraAdapterImpl::load_adapter(const std::string& path) {
  std::map<std::string, torch::Tensor> mine;
  for (const auto& p : target_->named_parameters())
    if (p.key().find(".lora_") != std::string::npos) mine[p.key()] = p.value();
  const SafetensorsFile f = SafetensorsFile::open(path);
  size_t loaded = 0;
  torch::NoGradGuard ng;
  for (const auto& info : f.tensors()) {
    std::string k = info.name;
    if (k.rfind(kPeftPrefix, 0) == 0) k = k.substr(std::strlen(kPeftPrefix));
    for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{{".lora.down.", ".lora_A."},
                                                                                   {".lora.up.", ".lora_B."},
                                                                                   {".lora_down.", ".lora_A."},
                                                                                   {".lora_up.", ".lora_B."}}) {
      const auto pos = k.find(from);
      if (pos != std::string::npos) k.replace(pos, from.size(), to);
    }
    auto it = mine.find(k);
    if (it == mine.end()) throw FormatError(path + ": adapter tensor '" + info.name + "' matches no adapted layer");
    torch::Tensor t = read_tensor(f, info);
    if (t.sizes() != it->second.sizes())
      throw FormatError(path + ": adapter tensor '" + info.name + "' has shape " + shape_string(t.sizes()) +
                        ", the layer needs " + shape_string(it->second.sizes()) + " (another rank?)");
    it->second.copy_(t.to(it->second.dtype()));
    ++loaded;
  }
  if (loaded != mine.size())
    throw FormatError(path + ": holds " + std::to_string(loaded) + " of the " + std::to_string(mine.size()) +
                      " adapter tensors");
}

void LoraAdapterImpl::merge() {
  for (auto* l : layers_) l->merge();
}

void LoraAdapterImpl::unmerge() {
  for (auto* l : layers_) l->unmerge();
}

namespace {

const Registration<ModuleFamily, LoraOptions> kLora(
    kLoraSchema,
    [](const LoraOptions& o, BuildContext& ctx) {
      auto target = ctx.need<ControlNetModule>().module;
      auto m = std::make_shared<LoraAdapterImpl>(target, o.targets, LoraSpec{o.rank, o.alpha, o.dropout});
      if (!o.weights.empty()) m->load_adapter(o.weights);
      spdlog::debug("lora: {} layers adapted", m->adapted().size());
      return m;
    },
    Wiring::needing<ControlNetModule>());

}  // namespace
}  // namespace dul
