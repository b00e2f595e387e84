#include "experiments/priors_run.h"

#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/io/file_identity.h"
#include "core/io/folder_lock.h"
#include "core/io/image_io.h"
#include "core/io/paths.h"
#include "core/prior_kinds.h"
#include "core/registry/build_context.h"
#include "core/runtime/log.h"
#include "core/runtime/parallel.h"
#include "core/runtime/progress.h"
#include "core/runtime/stopwatch.h"
#include "core/train/signals.h"
#include "datasets/cross_view_dataset.h"
#include "datasets/folder_scan.h"
#include "priors/prior_source.h"

namespace fs = std::filesystem;

namespace dul {

std::vector<PriorsJob> dataset_prior_jobs(const ComponentConfig& data) {
  BuildContext ctx;
  auto ds = build_component<DatasetFamily>(data, ctx);
  std::vector<PriorsJob> jobs;
  std::set<std::string> seen;
  auto add = [&](const DroneItem& d) {
    if (seen.insert(d.image).second) jobs.push_back({d.image, d.rel, ds->options().root, d.place, d.altitude});
  };
  try {
    for (const auto& d : ds->train_drone()) add(d);
  } catch (const SplitAbsent& e) {  // a split that is there but broken is an error
    spdlog::info("priors: no training split ({})", e.what());
  }
  try {
    for (const auto& s : ds->eval_sets()) {
      for (const auto& d : s.query_drone) add(d);
      for (const auto& d : s.gallery_drone) add(d);
    }
  } catch (const SplitAbsent& e) {  // a split that is there but broken is an error
    spdlog::info("priors: no test split ({})", e.what());
  }
  if (jobs.empty())
    throw FormatError(ds->options().root + ": no drone images in any split of the " + ds->format() + " layout");
  return jobs;
}

std::vector<PriorsJob> folder_prior_jobs(const std::string& dir) {
  if (!fs::is_directory(dir)) throw FormatError(dir + ": not a folder");
  std::vector<PriorsJob> jobs;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && is_image_file(e.path().string()))
      jobs.push_back({e.path().string(), relative_below(e.path().string(), dir), "", "", 0});
  std::sort(jobs.begin(), jobs.end(), [](const PriorsJob& a, const PriorsJob& b) { return a.rel < b.rel; });
  return jobs;
}

namespace {

std::string out_base(const PriorsRunOptions& o, const PriorsJob& j) {
  const fs::path rel(j.rel);
  return (fs::path(o.out) / rel.parent_path() / rel.stem()).string();
}

void link_or_copy(const std::string& from, const std::string& to) {
  fs::create_directories(fs::path(to).parent_path());
  std::error_code ec;
  fs::remove(to, ec);
  fs::create_hard_link(from, to, ec);
  if (ec) fs::copy_file(from, to, fs::copy_options::overwrite_existing);
}

}  // namespace

PriorsSummary run_priors(const std::vector<PriorsJob>& all, const PriorsConfig& cfg, const PriorsRunOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.shards < 1 || o.shard < 0 || o.shard >= o.shards)
    throw Error(fmt::format("priors: bad shard {}/{}", o.shard, o.shards));
  // One writer per folder and shard (the shards of a Slurm array write one --out at once, to
  // disjoint files); what a killed run left half-written goes first.
  const FolderLock lock = FolderLock::acquire(o.out, "dul priors", lock_name_for_shard(o.shard, o.shards));
  if (const int64_t n = remove_stale_temporaries(o.out, o.shards > 1 ? 3600 : 0))
    spdlog::info("priors: removed {} temporary files of an interrupted run", n);
  std::array<std::shared_ptr<PriorSource>, 3> sources;
  const std::array<const ComponentConfig*, 3> specs = {&cfg.edge, &cfg.semantic, &cfg.depth};
  for (int k = 0; k < 3; ++k) {
    if (!specs[static_cast<size_t>(k)]->enabled()) continue;
    BuildContext ctx;
    ctx.provide(PriorKindWanted{k});
    sources[static_cast<size_t>(k)] = build_component<PriorFamily>(*specs[static_cast<size_t>(k)], ctx);
  }

  // Group identical images: the first of a group is computed, the others linked to its outputs.
  std::vector<const PriorsJob*> mine;
  for (size_t k = 0; k < all.size(); ++k)
    if (static_cast<int>(k % static_cast<size_t>(o.shards)) == o.shard) mine.push_back(&all[k]);
  std::map<std::string, std::vector<const PriorsJob*>> groups;
  std::vector<std::string> order;
  for (const PriorsJob* j : mine) {
    const std::string key = file_content_key(j->image);  // links and copies of one image
    if (!groups.count(key)) order.push_back(key);
    groups[key].push_back(j);
  }

  PriorsSummary sum;
  sum.images = static_cast<int>(mine.size());
  std::mutex mu;
  Progress progress("priors", static_cast<int64_t>(order.size()), {10.0, 0.1, 24, "image"});
  parallel_for(static_cast<int64_t>(order.size()), o.jobs, [&](int64_t g) {
    throw_if_stopped("priors");
    const auto& members = groups.at(order[static_cast<size_t>(g)]);
    const PriorsJob& first = *members.front();
    const std::string base = out_base(o, first);
    auto done = [&](const std::string& b) {
      for (int k = 0; k < 3; ++k)
        if (sources[static_cast<size_t>(k)] && !fs::exists(b + "." + kPriorNames[static_cast<size_t>(k)] + ".png") &&
            !fs::exists(b + "." + kPriorNames[static_cast<size_t>(k)] + ".none"))
          return false;
      return true;
    };
    int computed = 0, skipped = 0, linked = 0;
    std::array<int, 3> written{0, 0, 0}, unavailable{0, 0, 0};
    std::string error;
    try {
      if (done(base)) {
        ++skipped;
      } else {
        PriorInput in{first.image, first.rel,   read_image(first.image, cv::IMREAD_COLOR),
                      first.root,  first.place, first.altitude};
        for (int k = 0; k < 3; ++k) {
          auto& src = sources[static_cast<size_t>(k)];
          if (!src) continue;
          const std::string file = base + "." + kPriorNames[static_cast<size_t>(k)];
          std::optional<PriorMap> m = src->compute(in);
          if (!m) {
            // Remember "unavailable" so that a rerun does not retry; the loader masks it.
            write_file_atomic(file + ".none",
                              "no " + std::string(kPriorNames[static_cast<size_t>(k)]) + " prior for this image\n");
            ++unavailable[static_cast<size_t>(k)];
            continue;
          }
          // The sidecar first: the .png is what marks the prior done.
          if (!m->meta.empty()) write_file_atomic(file + ".json", m->meta.dump(2) + "\n");
          write_image(file + ".png", m->map);
          ++written[static_cast<size_t>(k)];
        }
        ++computed;
      }
      for (size_t i = 1; i < members.size(); ++i) {
        const std::string other = out_base(o, *members[i]);
        if (done(other)) {
          ++skipped;
          continue;
        }
        for (const char* kind : kPriorNames)
          for (const char* ext : {".png", ".json", ".none"}) {
            const std::string from = base + "." + kind + ext;
            if (fs::exists(from)) link_or_copy(from, other + "." + kind + ext);
          }
        ++linked;
      }
    } catch (const Error& e) {
      error = e.what();
    }
    std::lock_guard<std::mutex> lock(mu);
    sum.computed += computed;
    sum.skipped += skipped;
    sum.linked += linked;
    for (int k = 0; k < 3; ++k) {
      sum.written[static_cast<size_t>(k)] += written[static_cast<size_t>(k)];
      sum.unavailable[static_cast<size_t>(k)] += unavailable[static_cast<size_t>(k)];
    }
    if (!error.empty()) {
      ++sum.failed;
      sum.errors.push_back(error);
    }
    progress.advance();
  });
  progress.finish();
  std::sort(sum.errors.begin(), sum.errors.end());
  sum.seconds = seconds_since(t0);
  return sum;
}

std::string format_summary(const PriorsSummary& s) {
  std::string out =
      fmt::format("{} images: {} computed, {} linked (identical files), {} already done, {} failed, in {:.1f} s\n",
                  s.images, s.computed, s.linked, s.skipped, s.failed, s.seconds);
  for (int k = 0; k < 3; ++k)
    out += fmt::format("  {:<9} {} written, {} unavailable\n", kPriorNames[static_cast<size_t>(k)],
                       s.written[static_cast<size_t>(k)], s.unavailable[static_cast<size_t>(k)]);
  for (const auto& e : s.errors) out += "error: " + e + "\n";
  return out;
}

}  // namespace dul
