// A describer that describes each item at several turns (datasets/image_turns.h):
// what retrieval has to do when a visual prompt lies in a reconstruction's own frame, whose
// in-plane turn against the north-up satellite is unknown (docs/stage1.md). The turned
// descriptors are pooled by the scoring (retrieval/pooled_scoring.h): best over the turns.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include <torch/types.h>

#include "datasets/image_turns.h"
#include "retrieval/descriptors.h"

namespace dul {

// Which image of an item the variants turn: the query's visual prompt, or the satellite.
enum class TurnedInput { Prompt, Satellite };

// `inner` describes each item at each of `turns` turns (and, with `mirrors`, of its mirror too):
// turns x (mirrors ? 2 : 1) descriptors per item, item-major. The other side keeps one.
class TurnedDescriber : public Describer {
 public:
  TurnedDescriber(std::shared_ptr<Describer> inner, TurnedInput what, int turns, bool mirrors = false);
  torch::Tensor drone(const DroneBatch& b) override;
  torch::Tensor satellite(const SatelliteBatch& b) override;
  bool needs_prompt() const override { return inner_->needs_prompt() || what_ == TurnedInput::Prompt; }
  bool drone_reads_prompt_only() const override { return inner_->drone_reads_prompt_only(); }
  int64_t drone_variants() const override { return what_ == TurnedInput::Prompt ? variants() : 1; }
  int64_t satellite_variants() const override { return what_ == TurnedInput::Satellite ? variants() : 1; }

 private:
  int64_t variants() const { return static_cast<int64_t>(angles_.size()) * (mirrors_ ? 2 : 1); }
  // [B, ...] x variants -> [B x variants, D], item-major.
  torch::Tensor each_variant(const torch::Tensor& image,
                             const std::function<torch::Tensor(const torch::Tensor&)>& describe) const;
  std::shared_ptr<Describer> inner_;
  TurnedInput what_;
  std::vector<double> angles_;
  bool mirrors_;
};

}  // namespace dul
