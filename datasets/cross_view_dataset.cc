// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "datasets/cross_view_dataset.h"

#include <filesystem>
#include <map>
#include <set>

#include "core/error.h"
#include "core/io/paths.h"
#include "core/runtime/log.h"
#include "datasets/folder_scan.h"

namespace fs = std::filesystem;

namespace dul {

void BadSampleLog::record(const std::string& message) {
  ++count_;
  std::lock_guard<std::mutex> lock(mu_);
  if (first_.size() < 20) first_.push_back(message);
}

std::vector<std::string> BadSampleLog::first_messages() const {
  std::lock_guard<std::mutex> lock(mu_);
  return first_;
}

void BadSampleLog::report(const std::string& what) const {
  if (count() == 0) return;
  spdlog::warn("{}: skipped {} bad samples (on_bad_sample: skip); the first:", what, count());
  for (const auto& m : first_messages()) spdlog::warn("  {}", m);
}

const std::vector<DroneItem>& CrossViewDataset::train_drone() {
  train_pairs();
  return train_.drone;
}

const std::vector<SatelliteItem>& CrossViewDataset::train_satellite() {
  train_pairs();
  return train_.satellite;
}

const std::vector<TrainPair>& CrossViewDataset::train_pairs() {
  std::call_once(train_once_, [&] {
    train_ = scan_train();
    hold_out_validation();
    pairs_ = pair_by_place(train_.drone, train_.satellite);
  });
  return pairs_;
}

const std::vector<EvalSet>& CrossViewDataset::validation_sets() {
  train_pairs();
  return val_;
}

void CrossViewDataset::hold_out_validation() {
  if (opts_.val_places <= 0) return;
  std::map<int64_t, std::string> places;  // label order
  for (const auto& s : train_.satellite) places.emplace(s.label, s.place);
  const int64_t n = static_cast<int64_t>(places.size());
  if (opts_.val_places >= n)
    throw ConfigError("val_places: " + std::to_string(opts_.val_places) + " of " + std::to_string(n) +
                      " training places would leave none to train on");
  std::set<std::string> held;
  std::vector<std::string> ordered;
  for (const auto& [label, place] : places) ordered.push_back(place);
  for (int64_t k = 0; k < opts_.val_places; ++k)
    held.insert(ordered[static_cast<size_t>((2 * k + 1) * n / (2 * opts_.val_places))]);
  EvalSet v;
  v.name = "val";
  TrainLists kept;
  for (auto& d : train_.drone) (held.count(d.place) ? v.query_drone : kept.drone).push_back(std::move(d));
  for (auto& s : train_.satellite) (held.count(s.place) ? v.query_satellite : kept.satellite).push_back(std::move(s));
  v.gallery_drone = v.query_drone;
  v.gallery_satellite = v.query_satellite;
  train_ = std::move(kept);
  val_ = {std::move(v)};
}

const std::vector<EvalSet>& CrossViewDataset::eval_sets() {
  std::call_once(eval_once_, [&] { eval_ = scan_eval(); });
  return eval_;
}

ScanIssues CrossViewDataset::scan_issues() const {
  std::lock_guard<std::mutex> lock(scan_mu_);
  return scan_issues_;
}

std::vector<ScannedClass> CrossViewDataset::scan(const std::string& dir) const {
  ScanIssues found;
  std::vector<ScannedClass> classes = scan_class_folders(dir, found);
  for (const auto& m : found.stray) spdlog::warn("data: {}", m);
  if (!found.bad.empty()) {
    if (opts_.on_bad_sample == BadSamplePolicy::Error)
      throw FormatError(found.bad.front() + (found.bad.size() > 1 ? " (and " + std::to_string(found.bad.size() - 1) +
                                                                        " more in " + dir + ")"
                                                                  : std::string()));
    for (const auto& m : found.bad) {
      spdlog::warn("data: {} (skipped)", m);
      bad_.record(m);
    }
  }
  std::lock_guard<std::mutex> lock(scan_mu_);
  scan_issues_.stray.insert(scan_issues_.stray.end(), found.stray.begin(), found.stray.end());
  scan_issues_.bad.insert(scan_issues_.bad.end(), found.bad.begin(), found.bad.end());
  return classes;
}

std::vector<DroneItem> CrossViewDataset::drone_items(const std::string& dir, int altitude) const {
  std::vector<DroneItem> out;
  for (const ScannedClass& c : scan(dir)) {
    for (const std::string& f : c.files) {
      DroneItem it;
      it.image = f;
      it.rel = relative_below(f, opts_.root);
      it.place = c.name;
      it.label = c.label;
      it.altitude = altitude;
      it.prompt = prompt_path(c.name, altitude, opts_.prompts_per_image ? fs::path(f).stem().string() : "");
      if (!opts_.text_prompts.empty())
        it.text_key = opts_.text_prompt_key == TextPromptKey::Place   ? c.name
                      : opts_.text_prompt_key == TextPromptKey::Image ? it.rel
                                                                      : "caption";
      it.priors = prior_paths(it.rel);
      out.push_back(std::move(it));
    }
  }
  return out;
}

std::vector<SatelliteItem> CrossViewDataset::satellite_items(const std::string& dir) const {
  std::vector<SatelliteItem> out;
  for (const ScannedClass& c : scan(dir))
    for (const std::string& f : c.files) out.push_back({f, relative_below(f, opts_.root), c.name, c.label});
  return out;
}

std::string CrossViewDataset::prompt_path(const std::string& place, int altitude, const std::string& image_stem) const {
  if (opts_.prompts_root.empty()) return "";
  fs::path p(opts_.prompts_root);
  if (altitude > 0) p /= std::to_string(altitude);
  if (!image_stem.empty()) return (p / place / (image_stem + ".png")).string();
  return (p / (place + ".png")).string();
}

std::array<std::string, 3> CrossViewDataset::prior_paths(const std::string& rel) const {
  std::array<std::string, 3> out;
  if (opts_.priors_root.empty()) return out;
  const fs::path r(rel);
  const fs::path base = fs::path(opts_.priors_root) / r.parent_path() / r.stem();
  for (size_t k = 0; k < 3; ++k) out[k] = base.string() + "." + kPriorNames[k] + ".png";
  return out;
}

std::vector<TrainPair> CrossViewDataset::pair_by_place(std::vector<DroneItem>& drone,
                                                       const std::vector<SatelliteItem>& sat) {
  std::map<std::string, size_t> by_place;
  for (size_t s = 0; s < sat.size(); ++s) by_place.emplace(sat[s].place, s);
  std::vector<TrainPair> pairs;
  std::vector<DroneItem> kept;
  std::string last_missing;
  for (auto& d : drone) {
    auto it = by_place.find(d.place);
    if (it == by_place.end()) {
      const std::string dir = fs::path(d.image).parent_path().string();
      const std::string msg = dir + ": place " + d.place + " has drone images but no satellite image";
      if (opts_.on_bad_sample == BadSamplePolicy::Error) throw FormatError(msg);
      if (dir != last_missing) spdlog::warn("{} (skipped)", msg);
      last_missing = dir;
      bad_.record(d.image + ": no satellite image for place " + d.place);
      continue;
    }
    pairs.push_back({kept.size(), it->second});
    kept.push_back(std::move(d));
  }
  drone = std::move(kept);
  return pairs;
}

}  // namespace dul
