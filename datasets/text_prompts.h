// Text-prompt tokens for the text-prompt ablation: one safetensors file of [N, D] float tensors
// (CLIP's last hidden state, N = 77, D = 768 for SD 1.5), named by place id ("0839") or by the
// image's path relative to the dataset root ("train/drone/0839/image-01.jpeg"), as
// data.text_prompt_key says. docs/text_prompt.md has the recipe that writes the file.
#pragma once

#include <map>
#include <memory>
#include <string>

#include <torch/types.h>

#include "core/config/fields.h"
#include "datasets/cross_view_options.h"

namespace dul {

class TextPromptTable {
 public:
  // Every tensor must be 2-D with one shape; a file that is not so is an error naming it.
  static std::shared_ptr<const TextPromptTable> load(const std::string& path);
  // The tokens of one key as float32 [N, D]; an unknown key is an error naming the file.
  torch::Tensor at(const std::string& key) const;
  size_t size() const { return tokens_.size(); }

 private:
  std::string path_;
  std::map<std::string, torch::Tensor> tokens_;
};

}  // namespace dul
