// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "datasets/data_check.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <set>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/io/image_io.h"
#include "core/runtime/log.h"
#include "core/runtime/parallel.h"
#include "core/runtime/progress.h"
#include "datasets/folder_scan.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

struct FileCheck {
  std::string path;
  std::string size_of;  // for priors: the image whose size it must match
  bool required = true;
};

template <class Item>
CountRow count(const std::string& split, const std::string& view, int altitude, const std::vector<Item>& items) {
  CountRow r{split, view, altitude, static_cast<int64_t>(items.size()), 0, 0};
  std::set<std::string> places;
  for (const auto& it : items) places.insert(it.place);
  r.places = static_cast<int64_t>(places.size());
  return r;
}

// Class folders with no image: legal, but worth a count.
int64_t empty_classes(const std::string& dir) {
  int64_t n = 0;
  if (!fs::is_directory(dir)) return 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    // Stray folders (not place ids) are skipped by the scan and named in a note, not counted.
    if (!e.is_directory() || !is_place_id(name)) continue;
    bool any = false;
    for (const auto& f : fs::directory_iterator(e.path())) any |= f.is_regular_file();
    n += any ? 0 : 1;
  }
  return n;
}

// An evaluation set's name is its altitude in metres (SUES-200) or empty.
int parse_altitude(const std::string& name) {
  if (name.size() > 6 || !is_place_id(name)) return 0;
  return std::stoi(name);
}

}  // namespace

DataCheckReport check_dataset(CrossViewDataset& ds, const DataCheckOptions& opts) {
  DataCheckReport rep;
  std::vector<FileCheck> files;
  auto add_drone = [&](const std::vector<DroneItem>& items) {
    for (const auto& d : items) {
      files.push_back({d.image, "", true});
      for (const auto& p : d.priors)
        if (!p.empty()) files.push_back({p, d.image, false});
      if (!d.prompt.empty()) files.push_back({d.prompt, "", true});
    }
  };
  auto add_sat = [&](const std::vector<SatelliteItem>& items) {
    for (const auto& s : items) files.push_back({s.image, "", true});
  };
  auto parent_of = [](const std::string& rel) { return fs::path(rel).parent_path().parent_path().string(); };

  // The root itself first: a missing root or a file is not "0 files, 0 bad".
  const fs::path root(ds.options().root);
  if (!fs::exists(root)) {
    rep.errors.push_back(root.string() + ": the dataset root does not exist");
    return rep;
  }
  if (!fs::is_directory(root)) {
    rep.errors.push_back(root.string() + ": the dataset root is a file, not a folder");
    return rep;
  }
  auto no_places = [&](const CountRow& r) {
    if (r.places == 0)
      rep.errors.push_back(fmt::format("{} {}{}: no places", r.split, r.view,
                                       r.altitude ? " at " + std::to_string(r.altitude) + " m" : ""));
  };
  // Every query place needs its match in the other view's gallery (or, for training, its pair).
  auto unmatched = [&](const std::string& what, const std::vector<std::string>& places,
                       const std::set<std::string>& other) {
    for (const auto& p : places)
      if (!other.count(p)) rep.errors.push_back(fmt::format("place {}: {}", p, what));
  };
  auto places_of = [](const auto& items) {
    std::set<std::string> out;
    for (const auto& it : items) out.insert(it.place);
    return out;
  };
  int absent = 0, splits = opts.test_split ? 2 : 1;

  try {
    const auto& drone = ds.train_drone();
    const auto& sat = ds.train_satellite();
    std::map<int, std::vector<DroneItem>> by_alt;
    for (const auto& d : drone) by_alt[d.altitude].push_back(d);
    if (by_alt.empty()) by_alt[0] = {};
    for (const auto& [h, items] : by_alt) {
      CountRow r = count("train", "drone", h, items);
      if (!items.empty())
        r.empty_places = empty_classes((fs::path(ds.options().root) / parent_of(items.front().rel)).string());
      rep.rows.push_back(r);
      no_places(r);
    }
    rep.rows.push_back(count("train", "satellite", 0, sat));
    no_places(rep.rows.back());
    add_drone(drone);
    add_sat(sat);
  } catch (const SplitAbsent& e) {
    rep.notes.push_back(std::string("no training split: ") + e.what());
    ++absent;
  } catch (const FormatError& e) {
    rep.errors.push_back(e.what());
  }
  try {
    if (opts.test_split) {
      for (const EvalSet& s : ds.eval_sets()) {
        const int h = parse_altitude(s.name);
        for (auto [view, items] : {std::pair<const char*, const std::vector<DroneItem>*>{"query_drone", &s.query_drone},
                                   {"gallery_drone", &s.gallery_drone}}) {
          rep.rows.push_back(count("test", view, h, *items));
          no_places(rep.rows.back());
        }
        for (auto [view, items] :
             {std::pair<const char*, const std::vector<SatelliteItem>*>{"query_satellite", &s.query_satellite},
              {"gallery_satellite", &s.gallery_satellite}}) {
          rep.rows.push_back(count("test", view, h, *items));
          no_places(rep.rows.back());
        }
        const auto qd = places_of(s.query_drone), qs = places_of(s.query_satellite);
        unmatched("query drone images but no gallery satellite image", {qd.begin(), qd.end()},
                  places_of(s.gallery_satellite));
        unmatched("a query satellite image but no gallery drone images", {qs.begin(), qs.end()},
                  places_of(s.gallery_drone));
        add_drone(s.query_drone);
        add_drone(s.gallery_drone);
        add_sat(s.query_satellite);
        add_sat(s.gallery_satellite);
      }
    }
  } catch (const SplitAbsent& e) {
    rep.notes.push_back(std::string("no test split: ") + e.what());
    ++absent;
  } catch (const FormatError& e) {
    rep.errors.push_back(e.what());
  }
  if (absent == splits)
    rep.errors.push_back(
        fmt::format("{}: none of the {} layout's splits is there (is the format right?)", root.string(), ds.format()));
  // What the scans skipped: stray entries are named; unreadable entries and places without
  // their pair (under on_bad_sample: skip) are errors of the check.
  for (const auto& m : ds.scan_issues().stray) rep.notes.push_back(m);
  for (const auto& m : ds.bad_samples().first_messages()) rep.errors.push_back(m);
  if (ds.bad_samples().count() > static_cast<int64_t>(ds.bad_samples().first_messages().size()))
    rep.errors.push_back(fmt::format("... {} bad samples in all", ds.bad_samples().count()));

  // Each file once, whatever split or view lists it.
  std::set<std::string> seen;
  std::vector<FileCheck> unique;
  for (auto& f : files)
    if (seen.insert(f.path).second) unique.push_back(std::move(f));

  std::mutex mu;
  std::unique_ptr<Progress> progress;
  if (opts.progress)
    progress = std::make_unique<Progress>("data check", static_cast<int64_t>(unique.size()),
                                          ProgressOptions{10.0, 0.1, 24, "file"});
  parallel_for(static_cast<int64_t>(unique.size()), opts.jobs, [&](int64_t k) {
    const FileCheck& f = unique[static_cast<size_t>(k)];
    try {
      if (!fs::exists(f.path)) {
        if (f.required) throw FormatError(f.path + ": missing");
      } else if (opts.decode || (opts.prior_sizes && !f.size_of.empty())) {
        const cv::Mat m = read_image(f.path, cv::IMREAD_UNCHANGED);
        if (opts.prior_sizes && !f.size_of.empty()) {
          const cv::Mat ref = read_image(f.size_of, cv::IMREAD_UNCHANGED);
          if (m.size() != ref.size())
            throw FormatError(f.path + ": prior is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                              " but its image " + f.size_of + " is " + std::to_string(ref.cols) + "x" +
                              std::to_string(ref.rows));
        }
      } else {
        check_image_file(f.path);
      }
    } catch (const FormatError& e) {
      std::lock_guard<std::mutex> lock(mu);
      rep.errors.push_back(e.what());
    }
    if (progress) progress->advance();
  });
  if (progress) progress->finish();
  std::sort(rep.errors.begin(), rep.errors.end());
  rep.files_checked = static_cast<int64_t>(unique.size());
  return rep;
}

int64_t check_training_files(CrossViewDataset& ds, int jobs) {
  DataCheckOptions o;
  o.decode = false;
  o.prior_sizes = false;
  o.test_split = false;
  o.progress = false;
  o.jobs = jobs;
  const DataCheckReport rep = check_dataset(ds, o);
  if (rep.errors.empty()) return 0;
  if (ds.options().on_bad_sample == BadSamplePolicy::Error) {
    std::string msg = fmt::format(
        "{} of {} training files are unreadable (data.on_bad_sample: skip drops them instead):", rep.errors.size(),
        rep.files_checked);
    for (size_t k = 0; k < std::min<size_t>(rep.errors.size(), 20); ++k) msg += "\n  " + rep.errors[k];
    if (rep.errors.size() > 20)
      msg += fmt::format("\n  ... and {} more (dul data check lists them all)", rep.errors.size() - 20);
    throw FormatError(msg);
  }
  for (const auto& e : rep.errors) spdlog::warn("data: skipping {}", e);
  spdlog::warn("data: {} of {} training files unreadable, their samples skipped (data.on_bad_sample: skip)",
               rep.errors.size(), rep.files_checked);
  return static_cast<int64_t>(rep.errors.size());
}

std::string format_report(const DataCheckReport& r) {
  std::string s =
      fmt::format("{:<8} {:<18} {:>8} {:>8} {:>8} {:>6}\n", "split", "view", "altitude", "images", "places", "empty");
  for (const auto& row : r.rows)
    s += fmt::format("{:<8} {:<18} {:>8} {:>8} {:>8} {:>6}\n", row.split, row.view,
                     row.altitude ? std::to_string(row.altitude) : "-", row.images, row.places, row.empty_places);
  for (const auto& n : r.notes) s += "note: " + n + "\n";
  s += fmt::format("{} files checked, {} bad\n", r.files_checked, r.errors.size());
  for (const auto& e : r.errors) s += "bad: " + e + "\n";
  return s;
}

}  // namespace dul
