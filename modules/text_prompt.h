// The text-prompt ablation: CLIP text-embedding tokens (N x D per place or per image, computed
// elsewhere: docs/text_prompt.md) enter the ControlNet's cross-attention in place of the visual
// prompt's projected tokens. The dataset reads the tokens (data.text_prompts); this module
// checks their shape and passes them through an optional trainable adapter, a D x D linear map
// initialised to the identity (the counterpart of the trainable projector).
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>

#include "modules/roles.h"

namespace dul {

class TextPromptImpl : public TextPromptRole {
 public:
  TextPromptImpl(int64_t tokens, int64_t dim, bool adapter);
  torch::Tensor forward(const torch::Tensor& tokens) override;  // [B, N, D] -> [B, N, D]
  int64_t tokens() const override { return tokens_; }
  int64_t dim() const override { return dim_; }

  torch::nn::Linear adapter{nullptr};

 private:
  int64_t tokens_, dim_;
};
TORCH_MODULE(TextPrompt);

}  // namespace dul
