#include "experiments/synthetic_data.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/config/loader.h"
#include "core/error.h"
#include "core/runtime/log.h"
#include "core/runtime/stopwatch.h"
#include "datasets/synthetic/stage1_views.h"
#include "datasets/synthetic/world.h"
#include "experiments/stand_in_weights.h"

namespace fs = std::filesystem;

namespace dul {

namespace {

std::string option(const ComponentConfig& data, const char* key) {
  const ConfigNode* n = data.options.find(key);
  if (!n || n->text().empty()) throw ConfigError(std::string("data.") + key + ": the synthetic data needs it set");
  return n->text();
}

// Written to a temporary folder and renamed: the world is complete or absent.
void make_world(const std::string& synth_config, const fs::path& root) {
  if (fs::exists(root / "synthetic" / "manifest.json")) {
    spdlog::info("world: {} exists, kept", root.string());
    return;
  }
  const fs::path tmp = root.string() + ".tmp";
  fs::remove_all(tmp);
  const auto o = parse_options<synth::SynthOptions>(load_config(synth_config), "");
  const synth::SynthSummary s = synth::write_world(o, tmp.string());
  fs::create_directories(root.parent_path());
  fs::rename(tmp, root);
  spdlog::info("world: {} places, {} UAV and {} satellite images in {:.1f} s", s.places, s.drone_images,
               s.satellite_images, s.seconds);
}

}  // namespace

SyntheticDataResult prepare_synthetic_data(const ExperimentConfig& cfg, const SyntheticDataOptions& o) {
  SyntheticDataResult r;
  auto t = SteadyClock::now();
  make_world(o.synth, option(cfg.data, "root"));
  r.world_s = seconds_since(t);

  // Priors before stage 1: COLMAP's depth fusion reads the depth priors.
  t = SteadyClock::now();
  PriorsRunOptions po;
  po.out = option(cfg.data, "priors_root");
  po.jobs = o.jobs;
  r.priors = run_priors(dataset_prior_jobs(cfg.data), cfg.priors, po);
  spdlog::info("priors: {}", format_summary(r.priors));
  if (r.priors.failed)
    throw Error(fmt::format("priors failed for {} images (first: {})", r.priors.failed, r.priors.errors.front()));
  r.priors_s = seconds_since(t);

  t = SteadyClock::now();
  RenderDatasetOptions ro;
  ro.out = option(cfg.data, "prompts_root");
  ro.source = o.colmap ? GeometrySource::Colmap : GeometrySource::Reconstructed;
  if (o.colmap && o.colmap_view_size > 0) {
    r.stage1_views = synth::write_stage1_views(option(cfg.data, "root"), o.colmap_view_size, o.jobs);
    ro.views_folder = synth::stage1_views_folder(o.colmap_view_size);
    spdlog::info("stage 1: COLMAP reads {}x{} px views ({} rendered now)", o.colmap_view_size, o.colmap_view_size,
                 r.stage1_views);
  }
  ro.jobs = o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  r.render = render_dataset(cfg.data, cfg.render, ro);
  spdlog::info("stage 1: {}", format_summary(r.render));
  if (r.render.failed) throw Error(fmt::format("stage 1 failed for {} places (see above)", r.render.failed));
  if (o.other_conditions && !o.colmap) {
    for (const char* c : {"truth", "flight_log"}) {
      RenderDatasetOptions co = ro;
      co.out = condition_prompts_root(ro.out, c);
      co.source = std::string(c) == "truth" ? GeometrySource::Synthetic : GeometrySource::Reconstructed;
      ComponentConfig spec = cfg.render;
      if (std::string(c) == "flight_log") spec.options.set("heading_from_flight_log", ConfigNode::scalar("true"));
      r.conditions[c] = render_dataset(cfg.data, spec, co);
      spdlog::info("stage 1 ({}): {}", c, format_summary(r.conditions[c]));
      if (r.conditions[c].failed)
        throw Error(fmt::format("stage 1 ({}) failed for {} places", c, r.conditions[c].failed));
    }
  }
  r.render_s = seconds_since(t);
  return r;
}

std::string condition_prompts_root(const std::string& prompts_root, const std::string& condition) {
  return (fs::path(prompts_root).parent_path() / (fs::path(prompts_root).filename().string() + "_" + condition))
      .string();
}

std::vector<std::string> synthetic_vae_overrides(const ExperimentConfig& cfg, const std::string& dir) {
  const ConfigNode* w = cfg.model.vae.options.find("weights");
  if ((w && !w->text().empty()) || cfg.vae_pretrain.steps == 0) return {};
  const VaePretrainResult r = pretrain_vae(cfg, cfg.vae_pretrain, dir);
  if (r.reused) spdlog::info("vae: the pre-trained stand-in in {} (scaling factor {:.4f})", dir, r.scaling_factor);
  // "{}": the shortest form that reads back as the same double.
  return {"model.vae.weights=" + r.weights, fmt::format("model.vae.scaling_factor={}", r.scaling_factor)};
}

std::vector<std::string> synthetic_prompt_encoder_overrides(const ExperimentConfig& cfg, const std::string& dir) {
  const ConfigNode* w = cfg.model.prompt_encoder.options.find("weights");
  if ((w && !w->text().empty()) || cfg.prompt_encoder_pretrain.steps == 0 || cfg.model.text_prompt.enabled()) return {};
  const PromptEncoderPretrainResult r = pretrain_prompt_encoder(cfg, cfg.prompt_encoder_pretrain, dir);
  if (r.reused) spdlog::info("prompt encoder: the pre-trained stand-in in {}", dir);
  return {"model.prompt_encoder.weights=" + r.weights};
}

Stage1Report stage1_report(const std::string& prompts_root, bool colmap) {
  Stage1Report rep;
  std::string& md = rep.markdown;
  // The frame columns come from the world's ground truth (the sidecars' evaluation_only): the
  // prompt's turn against north (deg), true metres per prompt metre, its centre's offset from the
  // satellite's (m), and the cameras' errors after the best similarity (% of the orbit, deg).
  md = "| Place | Geometry | Path | turn (deg) | scale | offset (m) | camera centre error (%) | camera turn error "
       "(deg) | Note |\n"
       "|---|---|---|---:|---:|---:|---:|---:|---|\n";
  std::vector<fs::path> sidecars;
  for (const auto& e : fs::directory_iterator(prompts_root))
    if (e.path().extension() == ".json" && e.path().filename() != "harmonization.json") sidecars.push_back(e.path());
  std::sort(sidecars.begin(), sidecars.end());
  for (const auto& p : sidecars) {
    std::ifstream in(p);
    nlohmann::json j;
    in >> j;
    const std::string path = j.value("path", "?");
    ++rep.paths[path];
    const std::string geometry = path == "perspective"
                                     ? "none (fallback)"
                                     : (colmap ? "COLMAP" : "known cameras as a reconstruction gives them");
    std::string frame;
    if (j.contains("evaluation_only")) {
      const auto& f = j["evaluation_only"]["frame_vs_truth"];
      frame = fmt::format("{:.1f} | {:.3f} | {:.2f} | {:.3f} | {:.3f}", f.value("turn_deg", 0.0), f.value("scale", 1.0),
                          f.value("offset_m", 0.0), 100 * f.value("center_error_rel", 0.0),
                          f.value("rotation_error_deg", 0.0));
    } else {
      frame = " | | | | ";
    }
    md += fmt::format("| {} | {} | {} | {} | {} |\n", j.value("place", p.stem().string()), geometry, path, frame,
                      j.value("reason", ""));
  }
  return rep;
}

}  // namespace dul
