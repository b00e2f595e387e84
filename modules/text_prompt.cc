#include "modules/text_prompt.h"
#include "core/registry/build_context.h"
#include "modules/text_prompt_options.h"

#include <torch/torch.h>

#include "core/error.h"
#include "modules/module_family.h"
#include "modules/provisions.h"
#include "modules/weights.h"

namespace dul {

TextPromptImpl::TextPromptImpl(int64_t tokens, int64_t dim, bool with_adapter) : tokens_(tokens), dim_(dim) {
  if (with_adapter) {
    adapter = register_module("adapter", torch::nn::Linear(dim, dim));
    torch::NoGradGuard ng;
    adapter->weight.copy_(torch::eye(dim));
    adapter->bias.zero_();
  }
}

torch::Tensor TextPromptImpl::forward(const torch::Tensor& t) {
  if (t.dim() != 3 || t.size(1) != tokens_ || t.size(2) != dim_)
    throw Error("text_prompt: expected tokens of shape [B, " + std::to_string(tokens_) + ", " + std::to_string(dim_) +
                "], got " + c10::str(t.sizes()) +
                " (is data.text_prompts set, and are the tokens CLIP's last hidden state?)");
  return adapter ? adapter(t) : t;
}

namespace {

const Registration<ModuleFamily, TextPromptOptions> kTextPrompt(
    kTextPromptSchema,
    [](const TextPromptOptions& o, BuildContext& ctx) {
      const int64_t dim = o.dim > 0 ? o.dim : ctx.need<ControlNetShape>().cross_attention_dim;
      auto m = std::make_shared<TextPromptImpl>(o.tokens, dim, o.adapter);
      if (!o.weights.empty()) load_weights(*m, o.weights);
      set_trainable(*m, o.trainable);
      return m;
    },
    Wiring::needing<ControlNetShape>());

}  // namespace
}  // namespace dul
