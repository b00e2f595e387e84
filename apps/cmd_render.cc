// dul render --images DIR --out OUT.png [--cloud FILE.ply] [--work DIR] [--poses DIR --depth DIR]
//            [--config CFG.yaml] [key.path=value ...]
// dul render-dataset --dataset ROOT --format F --out PROMPTS_ROOT [--shard i/N] [--jobs K]
#include <tuple>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <filesystem>

#include "apps/cmd_render.h"
#include "apps/shard_option.h"
#include "core/config/loader.h"
#include "core/formats/ply.h"
#include "core/io/atomic_file.h"
#include "core/io/image_io.h"
#include "core/registry/build_context.h"
#include "core/runtime/log.h"
#include "core/train/signals.h"
#include "datasets/folder_scan.h"
#include "datasets/synthetic/stage1_views.h"
#include "experiments/experiment_config.h"
#include "experiments/render_dataset.h"
#include "geometry/renderer.h"

namespace fs = std::filesystem;

namespace dul::apps {
namespace {

// The experiment config to read the renderer from: the given one, or the embedded base.
ResolvedConfig config_or_base(const std::string& path, const std::vector<std::string>& overrides) {
  return resolve_experiment(path.empty() ? "builtin:configs/base.yaml" : path, overrides);
}

std::string depth_for(const std::string& dir, const std::string& image) {
  const std::string stem = fs::path(image).stem().string();
  for (const std::string& name : {stem + ".png", stem + ".depth.png"})
    if (fs::exists(fs::path(dir) / name)) return (fs::path(dir) / name).string();
  return "";
}

}  // namespace

Runner setup_render(CLI::App& sub) {
  struct Args {
    std::string images, out, cloud, work, poses, depth, config;
    double depth_scale = 0;
    bool debug = false;
    std::vector<std::string> overrides;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("--images", a->images, "folder of one place's UAV images")->required();
  sub.add_option("--out", a->out, "orthophoto to write (PNG); its sidecar goes beside it (.json)")->required();
  sub.add_option("--cloud", a->cloud, "render this coloured PLY instead of reconstructing");
  sub.add_option("--work", a->work, "work folder (COLMAP workspace, logs, debug images)");
  sub.add_option("--poses", a->poses, "a COLMAP model of known poses (skips COLMAP)");
  sub.add_option("--depth", a->depth, "folder of depth maps <stem>.png or <stem>.depth.png for depth fusion");
  sub.add_option("--depth-scale", a->depth_scale,
                 "metres per unit of the depth PNGs (metric depth); 0: relative priors");
  sub.add_option("--config", a->config, "experiment config; its `render:` section selects the renderer");
  sub.add_flag("--debug", a->debug, "write the layers, the hole mask and the cloud into the work folder");
  sub.add_option("overrides", a->overrides, "dotted overrides, e.g. render.raster.supersample=3");
  return [a] {
    ResolvedConfig rc = config_or_base(a->config, a->overrides);
    RenderInput in;
    for (const auto& e : fs::directory_iterator(a->images))
      if (e.is_regular_file() && is_image_file(e.path().string())) in.images.push_back(e.path().string());
    std::sort(in.images.begin(), in.images.end());
    if (in.images.empty()) throw Error(a->images + ": no images");
    in.cloud_path = a->cloud;
    in.poses_dir = a->poses;
    in.work_dir = a->work.empty()
                      ? (fs::path(a->out).parent_path() / (fs::path(a->out).stem().string() + "_work")).string()
                      : a->work;
    in.depth_png_scale_m = a->depth_scale;
    in.debug = a->debug;
    if (!a->depth.empty())
      for (const auto& img : in.images) in.depth_maps.push_back(depth_for(a->depth, img));
    BuildContext ctx;
    auto renderer = build_component<RendererFamily>(rc.config.render, ctx);
    RenderResult r = renderer->render(in);
    write_image(a->out, r.image);
    const std::string side = fs::path(a->out).replace_extension(".json").string();
    write_file_atomic(side, r.sidecar.dump(2) + "\n");
    if (a->debug) {
      fs::create_directories(in.work_dir + "/debug");
      for (const auto& [name, img] : r.debug) {
        cv::Mat out8;
        if (img.depth() == CV_32F && img.channels() == 1)
          img.convertTo(out8, CV_8U, 255.0);
        else
          img.convertTo(out8, img.channels() == 3 ? CV_8UC3 : CV_8U);
        write_image(in.work_dir + "/debug/" + name + ".png", out8);
      }
      if (r.cloud.size()) write_ply(in.work_dir + "/debug/cloud.ply", r.cloud);
    }
    fmt::print("{}: path {}{} ({}x{}, hole fraction {:.3f})\n", a->out, r.sidecar.value("path", "?"),
               r.sidecar.value("reason", "").empty() ? "" : " because " + r.sidecar.value("reason", ""), r.image.cols,
               r.image.rows, r.sidecar.value("hole_fraction", 0.0));
    return 0;
  };
}

Runner setup_render_dataset(CLI::App& sub) {
  struct Args {
    std::string dataset, format = "university1652", out, config, shard = "0/1", work, priors_root;
    GeometrySource source = GeometrySource::Auto;
    std::string source_name = "auto";
    int jobs = 1, view_size = 0;
    bool debug = false, keep_geometry = false;
    std::vector<std::string> overrides;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("--dataset", a->dataset, "dataset root (official layout)")->required();
  sub.add_option("--view-size", a->view_size,
                 "a synthetic world: reconstruct from its views rendered again at this size (px), as dul demo --colmap "
                 "does; 0: the images");
  sub.add_option("--format", a->format, "university1652 or sues200")->capture_default_str();
  sub.add_option("--out", a->out, "prompts root to write")->required();
  sub.add_option("--shard", a->shard, "this shard of the places, i/N")->capture_default_str();
  sub.add_option("--jobs", a->jobs, "places rendered in parallel")->capture_default_str();
  sub.add_option(
         "--source", a->source_name,
         "auto (reconstructed on a synthetic world, else COLMAP), reconstructed (the known cameras as a reconstruction "
         "gives them), synthetic (the known poses in the world's own frame: an upper bound) or colmap")
      ->capture_default_str();
  sub.add_option("--priors-root", a->priors_root, "depth priors for depth fusion (the priors layout)");
  sub.add_option("--work", a->work, "work folder (default <out>/.work)");
  sub.add_option("--config", a->config, "experiment config; its `render:` section selects the renderer");
  sub.add_flag("--debug", a->debug, "keep debug output in the work folder");
  sub.add_flag("--keep-geometry", a->keep_geometry, "keep each place's cloud and poses (for the geometry prior)");
  sub.add_option("overrides", a->overrides, "dotted overrides, e.g. render.finish.output_size=512");
  return [a] {
    install_stop_handlers();  // a signal stops it between units of work: exit 128+N, what is done kept
    ResolvedConfig rc = config_or_base(a->config, a->overrides);
    ConfigNode n = ConfigNode::map(SourceLoc{"command line", 0, 0});
    n.set("type", ConfigNode::scalar(a->format));
    n.set("root", ConfigNode::scalar(a->dataset, true));
    if (!a->priors_root.empty()) n.set("priors_root", ConfigNode::scalar(a->priors_root, true));
    ComponentConfig data("dataset", a->format);
    Field<ComponentConfig>::read(n, data, "data");
    RenderDatasetOptions o;
    o.out = a->out;
    o.work = a->work;
    o.jobs = a->jobs;
    o.debug = a->debug;
    o.keep_geometry = a->keep_geometry;
    Field<GeometrySource>::read(ConfigNode::scalar(a->source_name, false, SourceLoc{"--source", 0, 0}), o.source,
                                "--source");
    if (a->view_size > 0) {
      synth::write_stage1_views(a->dataset, a->view_size, a->jobs);
      o.views_folder = synth::stage1_views_folder(a->view_size);
    }
    std::tie(o.shard, o.shards) = parse_shard(a->shard);
    const RenderDatasetSummary s = render_dataset(data, rc.config.render, o);
    fmt::print("{}", format_summary(s));
    return s.failed == 0 ? 0 : 1;
  };
}

const CommandSetup kRenderSetup("render", setup_render, Reach::TorchOnly);

const CommandSetup kRenderDatasetSetup("render-dataset", setup_render_dataset, Reach::TorchOnly);

}  // namespace dul::apps
