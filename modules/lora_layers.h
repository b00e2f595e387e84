// Linear and Conv2d layers that can carry a LoRA adapter. Their base parameters keep the plain
// layer's names ("weight", "bias"), so checkpoints of the original model load unchanged; an
// enabled adapter adds "lora_A.weight" (rank x in) and "lora_B.weight" (out x rank, initialised
// to zero, so the adapted layer starts as the base layer exactly). output = base(x) +
// (alpha / rank) * B(A(dropout(x))). merge() folds the adapter into the base weight for export,
// unmerge() takes it out again.
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/container/any.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

namespace dul {

struct LoraSpec {
  int64_t rank = 4;
  double alpha = 4.0;
  double dropout = 0.0;
};

class LoraCapable {
 public:
  virtual ~LoraCapable() = default;
  virtual void enable_lora(const LoraSpec& spec) = 0;
  virtual bool lora_enabled() const = 0;
  virtual void merge() = 0;
  virtual void unmerge() = 0;
  virtual bool merged() const = 0;
};

class LoraLinearImpl : public torch::nn::Module, public LoraCapable {
 public:
  LoraLinearImpl(int64_t in, int64_t out, bool bias = true);
  torch::Tensor forward(const torch::Tensor& x);
  void enable_lora(const LoraSpec& spec) override;
  bool lora_enabled() const override { return lora_A_.defined(); }
  void merge() override;
  void unmerge() override;
  bool merged() const override { return merged_; }

  torch::Tensor weight, bias;

 private:
  torch::Tensor delta() const;
  torch::Tensor lora_A_, lora_B_;  // registered as lora_A.weight / lora_B.weight
  std::shared_ptr<torch::nn::Module> a_mod_, b_mod_;
  double scale_ = 0, dropout_ = 0;
  bool merged_ = false;
};
TORCH_MODULE(LoraLinear);

class LoraConv2dImpl : public torch::nn::Module, public LoraCapable {
 public:
  LoraConv2dImpl(int64_t in, int64_t out, int64_t kernel, int64_t stride = 1, int64_t padding = 0, bool bias = true);
  torch::Tensor forward(const torch::Tensor& x);
  void enable_lora(const LoraSpec& spec) override;
  bool lora_enabled() const override { return lora_A_.defined(); }
  void merge() override;
  void unmerge() override;
  bool merged() const override { return merged_; }

  torch::Tensor weight, bias;

 private:
  torch::Tensor delta() const;
  int64_t stride_, padding_;
  torch::Tensor lora_A_, lora_B_;  // A: [rank, in, k, k] (same stride and padding), B: [out, rank, 1, 1]
  std::shared_ptr<torch::nn::Module> a_mod_, b_mod_;
  double scale_ = 0, dropout_ = 0;
  bool merged_ = false;
};
TORCH_MODULE(LoraConv2d);

}  // namespace dul
