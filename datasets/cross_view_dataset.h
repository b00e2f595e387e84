// The dataset family: a cross-view benchmark read from its official folder layout, plus
// optional roots of precomputed visual prompts and priors (layouts in docs/datasets.md):
//
//   prompts_root/<place>.png                   University-1652 (one prompt per place)
//   prompts_root/<altitude>/<place>.png        SUES-200 (one per place and altitude)
//   prompts_root/[<altitude>/]<place>/<image stem>.png   data.prompts_per_image: one per image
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
#include "core/registry/registry.h"
#include "datasets/cross_view_options.h"
#include "datasets/folder_scan.h"
#include "datasets/items.h"
#include "datasets/transforms.h"

namespace dul {

class TextPromptTable;  // datasets/text_prompts.h (LibTorch)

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
  // What the scans so far skipped: stray folders (skipped, logged) and image entries that are
  // not regular files (an error under on_bad_sample: error, else counted as bad samples).
  ScanIssues scan_issues() const;

 protected:
  struct TrainLists {
    std::vector<DroneItem> drone;
    std::vector<SatelliteItem> satellite;
  };
  virtual TrainLists scan_train() = 0;
  virtual std::vector<EvalSet> scan_eval() = 0;

  // scan_class_folders, with what it skipped logged, recorded, and under on_bad_sample: error
  // its bad entries an error naming them.
  std::vector<ScannedClass> scan(const std::string& dir) const;
  // Items of one class folder tree (<dir>/<place>/<files>); `altitude` is recorded on drones.
  std::vector<DroneItem> drone_items(const std::string& dir, int altitude) const;
  std::vector<SatelliteItem> satellite_items(const std::string& dir) const;
  // image_stem set: that image's own prompt (data.prompts_per_image), else the place's.
  std::string prompt_path(const std::string& place, int altitude, const std::string& image_stem = "") const;
  std::array<std::string, 3> prior_paths(const std::string& rel) const;
  // Pairs each drone image with its place's satellite; a place without one is an error naming
  // the drone folder, or (skip) its images are dropped and counted.
  std::vector<TrainPair> pair_by_place(std::vector<DroneItem>& drone, const std::vector<SatelliteItem>& sat);

  CrossViewOptions opts_;
  mutable BadSampleLog bad_;
  mutable std::mutex scan_mu_;
  mutable ScanIssues scan_issues_;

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
