// Reads dataset items into tensors: images as 3xHxW float normalised per view (RGB), priors as a
// 3xHxW stack in [0, 1] (edge, semantic, depth) with a 3-vector mask (1 present, 0 missing), and
// the visual prompt. Every failure names the file: an unreadable or truncated image, a prior of
// another size than its image. Under on_bad_sample: skip, the sample is dropped and counted.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <torch/types.h>

#include "datasets/cross_view_dataset.h"
#include "datasets/items.h"
#include "datasets/text_prompts.h"
#include "datasets/transforms.h"

namespace dul {

struct DroneSample {
  torch::Tensor image;       // [3, H, W]
  torch::Tensor priors;      // [3, H, W] in [0, 1]
  torch::Tensor prior_mask;  // [3]
  torch::Tensor prompt;      // [3, Hp, Wp] (text prompts: [N, D] tokens), undefined when prompts are off
  int64_t label = -1;
};

struct SatelliteSample {
  torch::Tensor image;  // [3, H, W]
  int64_t label = -1;
};

struct TrainSample {
  DroneSample drone;
  SatelliteSample satellite;
};

struct DroneBatch {
  torch::Tensor image, priors, prior_mask, prompt, label;
  int64_t size() const { return label.defined() ? label.size(0) : 0; }
};
struct SatelliteBatch {
  torch::Tensor image, label;
  int64_t size() const { return label.defined() ? label.size(0) : 0; }
};
struct TrainBatch {
  DroneBatch drone;
  SatelliteBatch satellite;
  std::vector<size_t> indices;  // the pair indices it holds, in order
};

DroneBatch collate(const std::vector<DroneSample>& s);
SatelliteBatch collate(const std::vector<SatelliteSample>& s);

class SampleReader {
 public:
  // `text`: the text-prompt ablation's tokens; items with a text_key read their prompt from it.
  SampleReader(TransformOptions transform, BadSamplePolicy policy, BadSampleLog* log, bool need_prompt,
               std::shared_ptr<const TextPromptTable> text = nullptr);

  std::optional<DroneSample> drone(const DroneItem& item, uint64_t seed, bool train) const;
  std::optional<SatelliteSample> satellite(const SatelliteItem& item, uint64_t seed, bool train) const;
  std::optional<TrainSample> pair(const DroneItem& d, const SatelliteItem& s, uint64_t seed, bool train) const;

  const TransformOptions& transform() const { return t_; }
  // Training pairs: per prompt path, the turn (deg) that brings its place's satellite into the
  // prompt's frame (datasets/prompt_registration.h), applied before the satellite's own draws.
  void set_satellite_turns(std::shared_ptr<const std::map<std::string, double>> turns) {
    sat_turns_ = std::move(turns);
  }

 private:
  // `turn`: the satellite's draw, which the prompt takes (flip and quarter turns) instead of its
  // own when `prompt_follows_satellite`, and whose flip the UAV image takes when
  // `drone_mirrors_with_satellite`.
  DroneSample read_drone(const DroneItem& item, uint64_t seed, bool train, const GeometricDraw* turn = nullptr) const;
  SatelliteSample read_satellite(const SatelliteItem& item, uint64_t seed, bool train, double turn_deg) const;
  template <class F>
  auto guarded(const std::string& what, F f) const -> std::optional<decltype(f())>;

  TransformOptions t_;
  BadSamplePolicy policy_;
  BadSampleLog* log_;
  bool need_prompt_;
  std::shared_ptr<const TextPromptTable> text_;
  std::shared_ptr<const std::map<std::string, double>> sat_turns_;
};

// The training pairs `idx` of `data` (its train_pairs()) read as one batch, each augmented by
// its own seed from (seed, epoch, index); pairs that fail to read under on_bad_sample: skip are
// left out (TrainBatch::indices lists those kept). What every trainer's loader makes.
TrainBatch read_train_batch(CrossViewDataset& data, const SampleReader& reader, const std::vector<size_t>& idx,
                            uint64_t seed, int64_t epoch);

// HxWx3 BGR 8-bit -> [3, H, W] float RGB, (x / 255 - mean) / std.
torch::Tensor image_to_tensor(const cv::Mat& bgr, const ViewTransformOptions& o);
// The inverse, for reports: [3, H, W] -> 8-bit BGR.
cv::Mat tensor_to_image(const torch::Tensor& chw, const ViewTransformOptions& o);

}  // namespace dul
