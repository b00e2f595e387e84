#include "datasets/text_prompts.h"
#include "datasets/cross_view_dataset.h"

#include <torch/torch.h>

#include "core/error.h"
#include "core/io/tensor_io.h"

namespace dul {

std::shared_ptr<const TextPromptTable> TextPromptTable::load(const std::string& path) {
  auto t = std::make_shared<TextPromptTable>();
  t->path_ = path;
  std::vector<int64_t> shape;
  for (auto& [name, x] : load_safetensors(path)) {
    if (x.dim() != 2)
      throw FormatError(path + ": tensor '" + name + "' has shape " + c10::str(x.sizes()) + "; text tokens are [N, D]");
    if (shape.empty()) shape = x.sizes().vec();
    if (x.sizes().vec() != shape)
      throw FormatError(path + ": tensor '" + name + "' has shape " + c10::str(x.sizes()) + ", the others " +
                        c10::str(shape));
    t->tokens_[name] = x.to(torch::kFloat).contiguous();
  }
  if (t->tokens_.empty()) throw FormatError(path + ": no text tokens in the file");
  return t;
}

torch::Tensor TextPromptTable::at(const std::string& key) const {
  auto it = tokens_.find(key);
  if (it == tokens_.end())
    throw FormatError(path_ + ": no text tokens named '" + key + "' (" + std::to_string(tokens_.size()) +
                      " entries; data.text_prompt_key says whether names are place ids or image paths)");
  return it->second;
}

// Here rather than in cross_view_dataset.cc, which stays torch-free for dul-lite.
std::shared_ptr<const TextPromptTable> CrossViewDataset::text_prompts() {
  std::call_once(text_once_, [&] {
    if (!opts_.text_prompts.empty()) text_ = TextPromptTable::load(opts_.text_prompts);
  });
  return text_;
}

}  // namespace dul
