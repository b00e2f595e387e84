#include "experiments/demo.h"

#include <chrono>
#include <filesystem>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/io/folder_lock.h"
#include "core/registry/build_context.h"
#include "core/runtime/log.h"
#include "core/runtime/runtime.h"
#include "core/runtime/stopwatch.h"
#include "core/train/signals.h"
#include "datasets/cross_view_dataset.h"
#include "experiments/contrastive_task.h"
#include "experiments/experiment_config.h"
#include "experiments/inference.h"
#include "experiments/stand_in_weights.h"
#include "experiments/synthetic_data.h"
#include "experiments/trainer.h"
#include "retrieval/baselines.h"
#include "retrieval/dataset_eval.h"
#include "retrieval/report.h"
#include "retrieval/turns.h"

namespace fs = std::filesystem;

namespace dul {

namespace {

double r1(const DatasetEvalResult& r, const std::string& direction) { return r.flat().at(direction + "/R@1"); }

}  // namespace

DemoOutcome run_demo(const DemoOptions& o) {
  const auto t0 = SteadyClock::now();
  const fs::path out = fs::absolute(o.out);
  const FolderLock lock = FolderLock::acquire(out.string(), "dul demo");  // one demo per --out
  // COLMAP prompts go to a folder of their own: a rerun with --colmap must not reuse (skip as
  // done) the prompts rendered from the known poses.
  const fs::path world = out / "world", prompts = out / (o.colmap ? "prompts_colmap" : "prompts"),
                 priors = out / "priors";

  std::vector<std::string> overrides = {"data.root=" + world.string(), "data.prompts_root=" + prompts.string(),
                                        "data.priors_root=" + priors.string(),
                                        "run.output_dir=" + (out / "runs").string()};
  if (o.colmap) overrides.push_back("run.name=demo_colmap");  // its own run, not a resume of the other
  overrides.insert(overrides.end(), o.overrides.begin(), o.overrides.end());
  const ResolvedConfig data_rc = resolve_experiment(o.config, overrides);
  if (data_rc.config.run.threads > 0) configure_threads(data_rc.config.run.threads);

  // 1-3. The world, its priors, its visual prompts.
  SyntheticDataOptions so;
  so.synth = o.synth;
  so.colmap = o.colmap;
  so.colmap_view_size = o.colmap_view_size;
  so.jobs = o.jobs;
  so.other_conditions = true;
  const SyntheticDataResult sd = prepare_synthetic_data(data_rc.config, so);
  throw_if_stopped("demo (after the world, its priors and prompts)");

  // 4. The stand-ins for pretrained weights: SD's VAE (unless the config names VAE weights) ...
  auto t = SteadyClock::now();
  const std::vector<std::string> vae = synthetic_vae_overrides(data_rc.config, (out / "vae").string());
  overrides.insert(overrides.end() - static_cast<std::ptrdiff_t>(o.overrides.size()), vae.begin(), vae.end());
  // ... and for the prompt encoder's ImageNet weights (it learns from that VAE and the prompts).
  const fs::path enc_dir = out / (o.colmap ? "prompt_encoder_colmap" : "prompt_encoder");
  const std::vector<std::string> enc =
      synthetic_prompt_encoder_overrides(resolve_experiment(o.config, overrides).config, enc_dir.string());
  overrides.insert(overrides.end() - static_cast<std::ptrdiff_t>(o.overrides.size()), enc.begin(), enc.end());
  const double t_stand_ins = seconds_since(t);
  throw_if_stopped("demo (after the stand-ins)");
  const ResolvedConfig rc = resolve_experiment(o.config, overrides);
  const ExperimentConfig& cfg = rc.config;
  const RenderDatasetSummary& rs = sd.render;
  const Stage1Report stage1 = stage1_report(prompts.string(), o.colmap);
  write_file_atomic((out / "stage1.md").string(), stage1.markdown);
  const double t_world = sd.world_s, t_priors = sd.priors_s, t_render = sd.render_s;

  // 5. Training (resumes a run the demo started before).
  t = SteadyClock::now();
  TrainInvocation inv;
  inv.config_path = o.config;
  inv.overrides = overrides;
  inv.command_line = "dul demo --out " + o.out;
  inv.resume = "auto";
  // A run stopped by a signal keeps its checkpoint; the demo stops too and resumes next time.
  auto stopped_by = [](const TrainResult& r, const char* what) {
    spdlog::warn("demo: {} stopped by signal {} after its checkpoint; run dul demo again to resume", what, r.signal);
    DemoOutcome stopped;
    stopped.signal = r.signal;
    return stopped;
  };
  const TrainResult tr = run_training(rc, inv);
  if (!tr.completed) return stopped_by(tr, "training");
  const double t_train = seconds_since(t);

  // 5b. The field's standard model, trained on the same pairs (configs/demo/contrastive.yaml).
  t = SteadyClock::now();
  std::vector<std::string> c_overrides = overrides;
  c_overrides.push_back(std::string("run.name=demo_contrastive") + (o.colmap ? "_colmap" : ""));
  const ResolvedConfig crc = resolve_experiment(o.contrastive_config, c_overrides);
  TrainInvocation cinv = inv;
  cinv.config_path = o.contrastive_config;
  cinv.overrides = c_overrides;
  const TrainResult ctr = run_training(crc, cinv);
  if (!ctr.completed) return stopped_by(ctr, "the contrastive baseline's training");
  const double t_contrastive = seconds_since(t);

  // 6. Evaluation of the trained model and the baselines, on the same sets with the same code.
  throw_if_stopped("demo (after training)");
  t = SteadyClock::now();
  BuildContext ctx;
  auto data = build_component<DatasetFamily>(cfg.data, ctx);
  const auto& sets = data->eval_sets();
  const DatasetEvalOptions& eo = cfg.eval;
  DiffusionUavLoc trained = load_trained_model(cfg, tr.run_dir);
  DiffusionUavLoc untrained = build_model(cfg, resolve_device(cfg.run.device));
  const int64_t sat_side = data->options().transform.satellite.size;
  // Every row through the same descriptor loop and metric code. The prompt rows are stage 1's
  // own output against the satellite: what stage 2 receives, so what it must improve on. The
  // prompt lies in a reconstruction's own frame, so every row that compares it with the
  // satellite meets it at the best of `turns` turns (and, for the pixels, mirrors too).
  const int turns = std::max(eo.descriptors.satellite_turns, 1);
  auto prompt_turned = [&](std::shared_ptr<Describer> d) {
    return std::make_unique<TurnedDescriber>(std::move(d), TurnedInput::Prompt, turns, true);
  };
  auto satellite_turned = [&](std::shared_ptr<Describer> d) {
    return std::make_unique<TurnedDescriber>(std::move(d), TurnedInput::Satellite, turns);
  };
  const std::string best_of = fmt::format("best of {} turns and mirrors", turns);
  std::vector<std::pair<std::string, std::unique_ptr<Describer>>> describers;
  describers.emplace_back(fmt::format("dul (trained, tiny; satellite at the best of {} turns)", turns),
                          std::make_unique<ModelDescriber>(trained, eo.descriptors));
  for (int64_t side : {8, 16})
    describers.emplace_back(fmt::format("visual prompt, raw-pixel cosine ({} px), {}", side, best_of),
                            prompt_turned(std::make_shared<RawPixelDescriber>(side, BaselineInput::Prompt)));
  // The strongest prompt-only variants a checker outside the project found in the world's own
  // frame (docs/demo-findings.md): each descriptor minus its own mean, each view minus its mean.
  describers.emplace_back("visual prompt, mean-centred raw-pixel cosine (8 px), " + best_of,
                          prompt_turned(std::make_shared<RawPixelDescriber>(8, BaselineInput::Prompt, true)));
  const std::string set_centred = "visual prompt, raw-pixel cosine (8 px), each view minus its mean, " + best_of;
  describers.emplace_back(set_centred, prompt_turned(std::make_shared<RawPixelDescriber>(8, BaselineInput::Prompt)));
  describers.emplace_back(
      fmt::format("visual prompt, VAE latent, satellite at the best of {} turns", turns),
      satellite_turned(std::make_shared<VaeLatentDescriber>(untrained, sat_side, BaselineInput::Prompt)));
  if (fs::exists(enc_dir / "prompt_encoder_probe.safetensors")) {
    PromptEncoderProbe probe = load_prompt_encoder_probe(enc_dir.string(), untrained->vae->config().latent_channels);
    probe.conv->to(resolve_device(cfg.run.device));
    describers.emplace_back(
        fmt::format("prompt encoder alone (its pre-training probe), satellite at the best of {} turns", turns),
        satellite_turned(std::make_shared<PromptEncoderProbeDescriber>(untrained, probe.conv, probe.up, sat_side)));
  }
  describers.emplace_back("untrained model", std::make_unique<ModelDescriber>(untrained, eo.descriptors));
  describers.emplace_back("VAE latents of the UAV image", std::make_unique<VaeLatentDescriber>(untrained, sat_side));
  describers.emplace_back("UAV image, raw-pixel cosine (32 px)", std::make_unique<RawPixelDescriber>(32));
  const std::string contrastive =
      "contrastive retrieval model (Sample4Geo's recipe, ResNet-18, UAV image <-> satellite)";
  describers.emplace_back(contrastive, load_contrastive_describer(crc.config, ctr.run_dir));
  // The contrastive model reads its images at its own config's sizes.
  const auto contrastive_data = build_component<DatasetFamily>(crc.config.data, ctx);
  std::vector<DatasetEvalResult> scores;
  for (auto& [name, d] : describers) {
    CrossViewDataset& ds = name == contrastive ? *contrastive_data : *data;
    std::vector<SetDescriptors> described = extract_sets(*d, ds, sets, eo);
    scores.push_back(
        score_sets(name == set_centred ? centre_each_view(std::move(described)) : std::move(described), eo));
  }
  const DatasetEvalResult& r_trained = scores.front();
  // Diagnostics, not baselines: the trained model with one input blanked shows what its
  // retrieval owes to each input (docs/demo-findings.md).
  const std::vector<std::pair<std::string, InputAblation>> ablations = {{"dul, prompt blanked", InputAblation::Prompt},
                                                                        {"dul, priors absent", InputAblation::Priors},
                                                                        {"dul, UAV image blanked", InputAblation::Uav}};
  std::vector<DatasetEvalResult> ablated;
  for (const auto& [name, a] : ablations) {
    ModelDescriber d(trained, eo.descriptors, a);
    ablated.push_back(score_sets(extract_sets(d, *data, sets, eo, &r_trained.sets), eo));  // the same satellites
  }
  // The other stage-1 conditions (not the benchmarks'; not counted in the exit status): the same
  // trained model and the strongest prompt row on the test places' prompts in the world's own
  // frame (an upper bound), and turned north-up by the flight logs (satellite as it is).
  std::vector<std::pair<std::string, DatasetEvalResult>> conditions;
  if (!o.colmap) {
    DescriptorOptions north_up = eo.descriptors;
    north_up.satellite_turns = 1;
    for (const auto& [c, label] : std::vector<std::pair<std::string, std::string>>{
             {"truth", "prompts in the world's own frame (upper bound)"},
             {"flight_log", "prompts north-up from the flight log (5 deg compass)"}}) {
      ComponentConfig cd = cfg.data;
      cd.options.set("prompts_root", ConfigNode::scalar(condition_prompts_root(prompts.string(), c), true));
      auto cdata = build_component<DatasetFamily>(cd, ctx);
      const auto& csets = cdata->eval_sets();
      // North-up prompts meet the satellite as it is: no turns to search.
      ModelDescriber as_is(trained, north_up);
      conditions.emplace_back("dul, " + label + ", satellite as it is",
                              score_sets(extract_sets(as_is, *cdata, csets, eo), eo));
      RawPixelDescriber pix(8, BaselineInput::Prompt);
      conditions.emplace_back("visual prompt 8 px, each view minus its mean, " + label,
                              score_sets(centre_each_view(extract_sets(pix, *cdata, csets, eo)), eo));
    }
  }
  const double t_eval = seconds_since(t);

  DemoOutcome res;
  std::vector<std::pair<std::string, const DatasetEvalResult*>> methods;
  for (size_t i = 0; i < describers.size(); ++i) methods.emplace_back(describers[i].first, &scores[i]);
  res.table = markdown_table(methods);
  std::vector<std::pair<std::string, const DatasetEvalResult*>> diagnostics = {methods.front()};
  for (size_t i = 0; i < ablations.size(); ++i) diagnostics.emplace_back(ablations[i].first, &ablated[i]);
  const std::string diagnostics_table = markdown_table(diagnostics);
  std::vector<std::pair<std::string, const DatasetEvalResult*>> other;
  for (const auto& [name, r] : conditions) other.emplace_back(name, &r);
  const std::string conditions_table = other.empty() ? std::string() : markdown_table(other);
  double best_d2s = 0, best_s2d = 0;
  for (size_t i = 1; i < methods.size(); ++i) {
    best_d2s = std::max(best_d2s, r1(*methods[i].second, "drone->satellite"));
    best_s2d = std::max(best_s2d, r1(*methods[i].second, "satellite->drone"));
  }
  res.margin_d2s = r1(r_trained, "drone->satellite") - best_d2s;
  res.margin_s2d = r1(r_trained, "satellite->drone") - best_s2d;
  res.beats_baselines = res.margin_d2s > 0 && res.margin_s2d > 0;

  // 7. What it wrote.
  nlohmann::json j;
  for (const auto& [name, r] : methods) j["methods"][name] = r->json();
  for (size_t i = 1; i < diagnostics.size(); ++i)
    j["diagnostics"][diagnostics[i].first] = diagnostics[i].second->json();
  for (const auto& [name, r] : other) j["other_conditions"][name] = r->json();
  j["condition"] =
      o.colmap ? "COLMAP's reconstructions" : "the known cameras as a reconstruction gives them (docs/stage1.md)";
  j["margin_r1_points"] = {{"drone->satellite", res.margin_d2s}, {"satellite->drone", res.margin_s2d}};
  j["beats_baselines"] = res.beats_baselines;
  j["run"] = tr.run_dir;
  // Per path over every prompt (a resumed run rendered only some); the reasons are this run's.
  j["stage1"] = {{"geometry", o.colmap ? "colmap" : "reconstructed"},
                 {"places", stage1.paths},
                 {"reasons", rs.reasons},
                 {"frames", rs.frames}};
  if (o.colmap) j["stage1"]["view_size_px"] = o.colmap_view_size;
  j["seconds"] = {{"world", t_world},        {"priors", t_priors},        {"stage1", t_render},
                  {"pretrain", t_stand_ins}, {"train", t_train},          {"contrastive", t_contrastive},
                  {"eval", t_eval},          {"total", seconds_since(t0)}};
  write_file_atomic((out / "results.json").string(), j.dump(2) + "\n");
  const std::string md =
      "# dul demo\n\nStage 1: " + j["condition"].get<std::string>() + ".\n\n" + res.table +
      "\n## The trained model with one input blanked\n\n" + diagnostics_table +
      (conditions_table.empty()
           ? ""
           : "\n## Other stage-1 conditions (not the benchmarks'; not counted)\n\n" + conditions_table) +
      "\n## Stage 1, per place\n\n" + stage1.markdown;
  write_file_atomic((out / "results.md").string(), md);
  ReportOptions rep;
  rep.title = "dul demo: the tiny model on the synthetic world";
  rep.table_markdown = res.table;
  const std::string html = write_report((out / "report").string(), r_trained, trained, *data, sets, rep);

  fmt::print("\n{}\n", res.table);
  if (!conditions_table.empty()) fmt::print("Other stage-1 conditions (not counted):\n\n{}\n", conditions_table);
  fmt::print("stage 1: {} ({} places; per place in {})\n", format_summary(rs), rs.places, (out / "stage1.md").string());
  if (o.colmap)
    fmt::print("stage 1: COLMAP reconstructed {} of {} places; {} took the perspective fallback\n",
               stage1.paths.count("ortho_layered") ? stage1.paths.at("ortho_layered") : 0, rs.places,
               stage1.paths.count("perspective") ? stage1.paths.at("perspective") : 0);
  fmt::print("R@1 over the best baseline: drone->satellite {:+.2f}, satellite->drone {:+.2f} points\n", res.margin_d2s,
             res.margin_s2d);
  fmt::print(
      "times: world {:.0f} s, priors {:.0f} s, stage 1 {:.0f} s, stand-in weights {:.0f} s, training {:.0f} s, "
      "contrastive baseline {:.0f} s, "
      "evaluation {:.0f} s; total {:.0f} s\n",
      t_world, t_priors, t_render, t_stand_ins, t_train, t_contrastive, t_eval, seconds_since(t0));
  fmt::print("results: {}\nreport:  {}\nrun:     {}\n", (out / "results.md").string(), html, tr.run_dir);
  return res;
}

}  // namespace dul
