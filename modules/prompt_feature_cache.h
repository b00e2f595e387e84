// The frozen prompt encoder's features, kept per prompt: a place's prompt (in each of its turns
// and flips) comes back every epoch, and every drone view of a place shares it at evaluation, so
// the ResNet-18 runs once per distinct prompt instead of once per sample. Keyed by a 128-bit
// hash of the prompt tensor's bytes, so any transform of the prompt is handled; only valid while
// the encoder's weights stay as they are (the model uses it only when the encoder is frozen,
// and clears it when weights are loaded). CPU tensors only: on CUDA the encoder is cheap and the
// bytes would have to come to the host to be hashed.
#pragma once

#include <cstdint>
#include <functional>
#include <unordered_map>

#include <torch/types.h>

#include "modules/prompt_encoder.h"

namespace dul {

class PromptFeatureCache {
 public:
  explicit PromptFeatureCache(int64_t budget_bytes) : budget_(budget_bytes) {}

  // The features of `prompt` [B, 3, H, W]: the cached rows, and `encode` run on each row not
  // cached yet. New rows are kept while the budget allows.
  PromptFeatures features(const torch::Tensor& prompt,
                          const std::function<PromptFeatures(const torch::Tensor&)>& encode);

  void clear();
  int64_t hits() const { return hits_; }
  int64_t misses() const { return misses_; }
  int64_t bytes() const { return bytes_; }

 private:
  struct Key {
    uint64_t a = 0, b = 0;
    bool operator==(const Key& o) const { return a == o.a && b == o.b; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const { return static_cast<size_t>(k.a); }
  };
  static Key key_of(const torch::Tensor& row);

  int64_t budget_;
  int64_t bytes_ = 0, hits_ = 0, misses_ = 0;
  std::unordered_map<Key, PromptFeatures, KeyHash> rows_;
};

}  // namespace dul
