#include "experiments/render_dataset.h"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <thread>

#include <fmt/format.h>

#include "core/config/yaml_io.h"
#include "core/error.h"
#include "core/formats/colmap_model.h"
#include "core/formats/ply.h"
#include "core/io/atomic_file.h"
#include "core/io/folder_lock.h"
#include "core/io/image_io.h"
#include "core/registry/build_context.h"
#include "core/runtime/log.h"
#include "core/runtime/parallel.h"
#include "core/runtime/progress.h"
#include "core/runtime/stopwatch.h"
#include "core/train/signals.h"
#include "datasets/cross_view_dataset.h"
#include "datasets/synthetic/simulated_reconstruction.h"
#include "datasets/synthetic/world.h"
#include "geometry/finishing.h"
#include "geometry/frame_vs_truth.h"
#include "geometry/renderer.h"

namespace fs = std::filesystem;

namespace dul {

const EnumTable<GeometrySource>& enum_table(GeometrySource) {
  static const EnumTable<GeometrySource> t = {{"auto", GeometrySource::Auto},
                                              {"colmap", GeometrySource::Colmap},
                                              {"synthetic", GeometrySource::Synthetic},
                                              {"reconstructed", GeometrySource::Reconstructed}};
  return t;
}

namespace {

struct PlaceGroup {
  std::string place;
  int altitude = 0;
  std::vector<const DroneItem*> items;  // distinct images, by file name
};

std::vector<PlaceGroup> place_groups(CrossViewDataset& ds) {
  std::map<std::pair<int, std::string>, PlaceGroup> groups;
  std::map<std::pair<int, std::string>, std::set<std::string>> names;
  auto add = [&](const DroneItem& d) {
    const auto key = std::make_pair(d.altitude, d.place);
    PlaceGroup& g = groups[key];
    g.place = d.place;
    g.altitude = d.altitude;
    if (names[key].insert(fs::path(d.image).filename().string()).second) g.items.push_back(&d);
  };
  try {
    for (const auto& d : ds.train_drone()) add(d);
  } catch (const SplitAbsent& e) {  // a split that is there but broken is an error
    spdlog::info("render-dataset: no training split ({})", e.what());
  }
  try {
    for (const auto& s : ds.eval_sets())
      for (const auto& d : s.gallery_drone) add(d);
  } catch (const SplitAbsent& e) {  // a split that is there but broken is an error
    spdlog::info("render-dataset: no test split ({})", e.what());
  }
  if (groups.empty())
    throw FormatError(ds.options().root + ": no drone images in any split of the " + ds.format() + " layout");
  std::vector<PlaceGroup> out;
  for (auto& [k, g] : groups) out.push_back(std::move(g));
  return out;
}

std::string satellite_folder(CrossViewDataset& ds) {
  try {
    const auto& sat = ds.train_satellite();
    if (!sat.empty()) return fs::path(sat.front().image).parent_path().parent_path().string();
  } catch (const FormatError&) {
  }
  return "";
}

}  // namespace

RenderDatasetSummary render_dataset(const ComponentConfig& data, const ComponentConfig& renderer_spec,
                                    const RenderDatasetOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.shards < 1 || o.shard < 0 || o.shard >= o.shards)
    throw Error(fmt::format("render-dataset: bad shard {}/{}", o.shard, o.shards));
  BuildContext ctx;
  auto ds = build_component<DatasetFamily>(data, ctx);
  const fs::path out(o.out), work = o.work.empty() ? out / ".work" : fs::path(o.work);
  // One writer per folder and shard; what a killed run left half-written goes first.
  const FolderLock lock =
      FolderLock::acquire(out.string(), "dul render-dataset", lock_name_for_shard(o.shard, o.shards));
  if (const int64_t n = remove_stale_temporaries(out.string(), o.shards > 1 ? 3600 : 0))
    spdlog::info("render-dataset: removed {} temporary files of an interrupted run", n);

  // The harmonisation reference defaults to the dataset's training satellites, summarised once.
  ComponentConfig spec = renderer_spec;
  {
    ConfigNode* fin = spec.options.find("finish");
    const ConfigNode* ref = fin ? fin->find("reference") : nullptr;
    const ConfigNode* how = fin ? fin->find("harmonize") : nullptr;
    const bool off = how && how->is_scalar() && how->text() == "none";
    if (!off && (!ref || ref->text().empty())) {
      const std::string sats = satellite_folder(*ds);
      if (!sats.empty()) {
        const std::string stats = (out / "harmonization.json").string();
        if (!fs::exists(stats)) save_color_stats(stats, load_reference_stats(sats));
        if (!fin) fin = &spec.options.set("finish", ConfigNode::map());
        fin->set("reference", ConfigNode::scalar(stats, true));
      }
    }
  }
  auto renderer = build_component<RendererFamily>(spec, ctx);

  // A synthetic world's own record of how its reconstruction behaves (reconstructed source).
  const fs::path manifest = fs::path(ds->options().root) / "synthetic" / "manifest.json";
  const bool world = fs::exists(manifest);
  const GeometrySource source =
      o.source == GeometrySource::Auto ? (world ? GeometrySource::Reconstructed : GeometrySource::Colmap) : o.source;
  synth::SynthOptions world_options;
  if (world) world_options = synth::recorded_options(ds->options().root);

  const std::vector<PlaceGroup> all = place_groups(*ds);
  std::vector<const PlaceGroup*> mine;
  for (size_t k = 0; k < all.size(); ++k)
    if (static_cast<int>(k % static_cast<size_t>(o.shards)) == o.shard) mine.push_back(&all[k]);

  RenderDatasetSummary sum;
  sum.places = static_cast<int>(mine.size());
  std::mutex mu;
  Progress progress("render-dataset", static_cast<int64_t>(mine.size()), {10.0, 0.1, 24, "place"});
  parallel_for(static_cast<int64_t>(mine.size()), o.jobs, [&](int64_t k) {
    throw_if_stopped("render-dataset");
    const PlaceGroup& g = *mine[static_cast<size_t>(k)];
    const fs::path dir = g.altitude ? out / std::to_string(g.altitude) : out;
    const fs::path png = dir / (g.place + ".png"), side = dir / (g.place + ".json");
    if (fs::exists(png) && fs::exists(side)) {
      std::lock_guard<std::mutex> lock(mu);
      ++sum.skipped;
      progress.advance();
      return;
    }
    RenderInput in;
    for (const DroneItem* d : g.items) in.images.push_back(d->image);
    const fs::path gt =
        fs::path(ds->options().root) / "synthetic" / g.place / (g.altitude ? std::to_string(g.altitude) : "");
    const bool has_truth = fs::exists(gt / "sparse");
    const bool known = source != GeometrySource::Colmap && has_truth;
    if (source != GeometrySource::Colmap && !has_truth)
      throw Error(gt.string() + ": no synthetic ground truth for place " + g.place);
    in.work_dir = (work / (g.altitude ? std::to_string(g.altitude) + "_" + g.place : g.place)).string();
    if (known) {
      in.poses_dir = (gt / "sparse").string();
      for (const auto& img : in.images)
        in.depth_maps.push_back((gt / "depth" / (fs::path(img).stem().string() + ".png")).string());
      in.depth_png_scale_m = 0.01;
      if (source == GeometrySource::Reconstructed) {
        // The known cameras in a frame of their own, with a reconstruction's pose errors; the
        // depth maps in its units (1 cm of the PNG = 0.01 x scale units).
        const synth::SimulatedReconstruction sim = synth::simulate_reconstruction(
            colmap::read_model(in.poses_dir), world_options.reconstruction,
            synth::place_seed(world_options.seed, g.place) + static_cast<uint64_t>(g.altitude));
        in.poses_dir = (fs::path(in.work_dir) / "reconstruction").string();
        colmap::write_text_model(in.poses_dir, sim.model);
        in.depth_png_scale_m = 0.01 * sim.scale;
        in.depth_in_model_units = true;
      }
    } else {
      for (const DroneItem* d : g.items) in.depth_maps.push_back(d->priors[kPriorDepth]);
      // Depth fusion resizes each prior to its view, so the larger views keep the same priors.
      if (!o.views_folder.empty() && fs::is_directory(gt / o.views_folder))
        for (auto& img : in.images) img = (gt / o.views_folder / fs::path(img).filename()).string();
    }
    in.debug = o.debug;
    std::string path, reason;
    nlohmann::json frame;
    try {
      RenderResult r = renderer->render(in);
      r.sidecar["place"] = g.place;
      if (g.altitude) r.sidecar["altitude"] = g.altitude;
      r.sidecar["images"] = in.images.size();
      if (o.keep_geometry && r.cloud.size()) {
        const fs::path gdir = fs::path(in.work_dir) / "geometry";
        fs::create_directories(gdir);
        write_ply((gdir / "cloud.ply").string(), r.cloud);
        colmap::write_text_model((gdir / "sparse").string(), r.poses);
      }
      if (has_truth && r.poses.images.size() >= 3 && r.sidecar.contains("plane")) {
        // For the report: the prompt's frame against the satellite's (no stage reads it).
        nlohmann::json scene;
        std::ifstream(fs::path(ds->options().root) / "synthetic" / g.place / "scene.json") >> scene;
        const auto& c = scene.at("satellite").at("center");
        const FrameVsTruth f = frame_vs_truth(r.sidecar, r.poses, colmap::read_model((gt / "sparse").string()),
                                              {c.at(0).get<double>(), c.at(1).get<double>()});
        r.sidecar["evaluation_only"] = {
            {"note", "the synthetic world's ground truth, for the report: no stage reads it"},
            {"frame_vs_truth", f.json()}};
      }
      if (r.sidecar.contains("evaluation_only"))
        frame = {
            {"place", g.place}, {"altitude", g.altitude}, {"frame", r.sidecar["evaluation_only"]["frame_vs_truth"]}};
      // Per-image prompts first: the sidecar, written last, marks the place as done.
      // An image the reconstruction did not register has no framing of its own: it takes the place's.
      if (!r.per_image.empty()) {
        fs::create_directories(dir / g.place);
        for (const DroneItem* d : g.items) {
          const std::string name = fs::path(d->image).filename().string();
          const auto it = r.per_image.find(name);
          write_image((dir / g.place / (fs::path(name).stem().string() + ".png")).string(),
                      it != r.per_image.end() ? it->second : r.image);
        }
      }
      write_image(png.string(), r.image);
      write_file_atomic(side.string(), r.sidecar.dump(2) + "\n");
      path = r.sidecar.value("path", "?");
      reason = r.sidecar.value("reason", "");
    } catch (const Error& e) {
      path = "failed";
      reason = e.what();
      spdlog::error("render-dataset: place {}: {}", g.place, e.what());
    }
    std::lock_guard<std::mutex> lock(mu);
    if (path == "failed") {
      ++sum.failed;
    } else {
      ++sum.rendered;
      ++sum.paths[path];
    }
    if (!reason.empty()) ++sum.reasons[reason.substr(0, 120)];
    if (!frame.is_null()) sum.frames.push_back(frame);
    progress.advance();
  });
  progress.finish();
  ds->bad_samples().report("render-dataset");
  sum.seconds = seconds_since(t0);
  return sum;
}

std::string format_frames(const std::vector<nlohmann::json>& frames) {
  std::map<std::string, std::vector<double>> v;
  for (const auto& f : frames)
    for (const char* k :
         {"turn_deg", "scale", "offset_m", "center_error_rel", "center_error_m", "rotation_error_deg"}) {
      const double x = f.at("frame").at(k).get<double>();
      v[k].push_back(std::string(k) == "turn_deg" ? std::abs(x) : x);
    }
  auto q = [](std::vector<double> x, double p) {
    std::sort(x.begin(), x.end());
    return x[static_cast<size_t>(std::lround(p * static_cast<double>(x.size() - 1)))];
  };
  std::string out = fmt::format(
      "  the prompts' frame against the satellite's (ground truth, {} places): 10% / median / 90%\n", frames.size());
  for (const auto& [k, x] : v)
    out += fmt::format("    {:<20} {:8.4g} {:8.4g} {:8.4g}\n", k == "turn_deg" ? "|turn_deg|" : k, q(x, 0.1), q(x, 0.5),
                       q(x, 0.9));
  return out;
}

std::string format_summary(const RenderDatasetSummary& s) {
  std::string out = fmt::format("{} places: {} rendered, {} already done, {} failed, in {:.1f} s\n", s.places,
                                s.rendered, s.skipped, s.failed, s.seconds);
  for (const auto& [p, n] : s.paths) out += fmt::format("  path {:<14} {}\n", p, n);
  for (const auto& [r, n] : s.reasons) out += fmt::format("  {} x {}\n", n, r);
  if (!s.frames.empty()) out += format_frames(s.frames);
  return out;
}

}  // namespace dul
