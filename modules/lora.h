// The lora module: LoRA adapters on named layers of the ControlNet (default targets to_q, to_k,
// to_v and to_out.0 of every attention; any Linear or Conv2d of the model can be named). Only
// the adapters train. They are saved and loaded as their own safetensors file with peft's names
// ("base_model.model.<layer>.lora_A.weight"), and merge into (and out of) the base weights for
// export.
#pragma once

#include <string>
#include <vector>

#include <torch/nn/module.h>

#include "core/io/tensor_io.h"
#include "modules/lora_layers.h"
#include "modules/module_family.h"
#include "modules/roles.h"

namespace dul {

class LoraAdapterImpl : public LoraRole {
 public:
  // Enables adapters on every LoRA-capable layer of `target` whose name ends with one of `targets`.
  LoraAdapterImpl(std::shared_ptr<torch::nn::Module> target, const std::vector<std::string>& targets,
                  const LoraSpec& spec);
  const std::vector<std::string>& adapted() const { return names_; }
  const LoraSpec& spec() const override { return spec_; }
  std::vector<torch::Tensor> adapter_parameters() const override;
  NamedTensors adapter_state() const override;  // peft names
  void save_adapter(const std::string& path) const override;
  void load_adapter(
      const std::string& path) override;  // peft names, or without the prefix, or lora.down/up / lora_down/up
  void merge() override;
  void unmerge() override;

 private:
  std::shared_ptr<torch::nn::Module> target_;
  LoraSpec spec_;
  std::vector<std::string> names_;
  std::vector<LoraCapable*> layers_;
};
TORCH_MODULE(LoraAdapter);

}  // namespace dul
