// The dataset family: a cross-view benchmark read from its official folder layout, plus
// optional roots of precomputed visual prompts and priors (layouts in docs/datasets.md):
//
//   prompts_root/<place>.png                   University-1652 (one prompt per place)
//   prompts_root/<altitude>/<place>.png        SUES-200 (one per place and altitude)
//   priors_root/<image path minus extension>.{edge,semantic,depth}.png   mirrors the image tree
//
// Lists are scanned lazily: training lists on first use of train_*(), evaluation sets on
// first use of eval_sets(), so a machine holding only one split can use it.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry.h"
#include "datasets/items.h"
#include "datasets/text_prompts.h"
#include "datasets/transforms.h"

namespace dul {

enum class BadSamplePolicy { Error, Skip };
const EnumTable<BadSamplePolicy>& enum_table(BadSamplePolicy);

struct CrossViewOptions {
  std::string root;          // the benchmark's root folder
  std::string prompts_root;  // "" : no visual prompts
  std::string priors_root;   // "" : no precomputed priors
  BadSamplePolicy on_bad_sample = BadSamplePolicy::Error;
  int64_t val_places = 0;    // training places held out as the validation set
  std::string text_prompts;  // "" : visual prompts; else the text-prompt ablation's token file
  TextPromptKey text_prompt_key = TextPromptKey::Place;
  TransformOptions transform;

  template <class V>
  void visit(V& v) {
    v("root", root, "the benchmark's root folder (official layout)");
    v("prompts_root", prompts_root, "root of the visual prompts (orthophotos); empty: none");
    v("priors_root", priors_root, "root of the precomputed priors, mirroring the image tree; empty: none");
    v("on_bad_sample", on_bad_sample, "error: stop at an unreadable or inconsistent sample; skip: count and drop it");
    v("val_places", val_places,
      "hold this many training places out (evenly spaced in label order) as the validation set: not trained on, "
      "scored by the validation hook and dul select-t");
    v("text_prompts", text_prompts, "text-prompt ablation: safetensors of CLIP tokens per place or image, read in place of the visual prompts");
    v("text_prompt_key", text_prompt_key, "text_prompts names: place (place id) or image (image path relative to root)");
    v("transform", transform, "per-view resize, augmentation and normalisation");
  }
  void validate() const {
    require(!root.empty(), "root", "must name the dataset's root folder");
    require(val_places >= 0, "val_places", "must be >= 0");
  }
};

// Counts skipped samples (on_bad_sample: skip) so they can be reported at the end.
class BadSampleLog {
 public:
  void record(const std::string& message);
  int64_t count() const { return count_.load(); }
  std::vector<std::string> first_messages() const;
  void report(const std::string& what) const;  // logs a summary when anything was skipped

 private:
  std::atomic<int64_t> count_{0};
  mutable std::mutex mu_;
  std::vector<std::string> first_;
};

class CrossViewDataset {
 public:
  explicit CrossViewDataset(CrossViewOptions opts) : opts_(std::move(opts)) {}
  virtual ~CrossViewDataset() = default;
  virtual std::string format() const = 0;

  const std::vector<DroneItem>& train_drone();
  const std::vector<SatelliteItem>& train_satellite();
  const std::vector<TrainPair>& train_pairs();
  const std::vector<EvalSet>& eval_sets();
  // The held-out training places (val_places > 0) as one set named "val"; empty otherwise.
  const std::vector<EvalSet>& validation_sets();

  const CrossViewOptions& options() const { return opts_; }
  // The text-prompt tokens (loaded on first use); null without data.text_prompts.
  std::shared_ptr<const TextPromptTable> text_prompts();
  BadSampleLog& bad_samples() { return bad_; }

 protected:
  struct TrainLists {
    std::vector<DroneItem> drone;
    std::vector<SatelliteItem> satellite;
  };
  virtual TrainLists scan_train() = 0;
  virtual std::vector<EvalSet> scan_eval() = 0;

  // Items of one class folder tree (<dir>/<place>/<files>); `altitude` is recorded on drones.
  std::vector<DroneItem> drone_items(const std::string& dir, int altitude) const;
  std::vector<SatelliteItem> satellite_items(const std::string& dir) const;
  std::string prompt_path(const std::string& place, int altitude) const;
  std::array<std::string, 3> prior_paths(const std::string& rel) const;
  // Pairs each drone image with its place's satellite; a place without one is an error naming
  // the drone folder, or (skip) its images are dropped and counted.
  std::vector<TrainPair> pair_by_place(std::vector<DroneItem>& drone, const std::vector<SatelliteItem>& sat);

  CrossViewOptions opts_;
  BadSampleLog bad_;

 private:
  std::once_flag train_once_, eval_once_, text_once_;
  std::shared_ptr<const TextPromptTable> text_;
  void hold_out_validation();

  TrainLists train_;
  std::vector<TrainPair> pairs_;
  std::vector<EvalSet> val_;
  std::vector<EvalSet> eval_;
};

struct DatasetFamily {
  using Product = CrossViewDataset;
  static constexpr const char* name = "dataset";
};

}  // namespace dul
