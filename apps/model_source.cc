#include "apps/model_source.h"

#include <filesystem>

#include <CLI/CLI.hpp>

#include "core/error.h"
#include "core/registry/build_context.h"
#include "core/runtime/runtime.h"
#include "experiments/bundle.h"
#include "experiments/inference.h"

namespace fs = std::filesystem;

namespace dul::apps {

namespace {

bool is_override(const std::string& s) { return s.find('=') != std::string::npos; }

}  // namespace

void add_model_source(CLI::App& sub, ModelSourceArgs& a) {
  sub.add_option("args", a.positional,
                 "[CFG.yaml] [key.path=value ...]: the config (default: the checkpoint's run config) and overrides");
  auto* ck = sub.add_option("--checkpoint", a.checkpoint,
                            "a checkpoint folder, its model.safetensors, or a run folder (its newest checkpoint)");
  auto* bu = sub.add_option("--bundle", a.bundle, "an inference bundle written by dul export");
  ck->excludes(bu);
}

LoadedModel load_model_source(const ModelSourceArgs& a) {
  std::string config;
  std::vector<std::string> overrides;
  for (const auto& p : a.positional) {
    if (is_override(p))
      overrides.push_back(p);
    else if (config.empty())
      config = p;
    else
      throw ConfigError("'" + p + "': one config file only (overrides are key.path=value)");
  }
  LoadedModel out;
  if (!a.bundle.empty()) {
    if (!config.empty())
      throw ConfigError("--bundle carries its own config; pass overrides (key=value) instead of " + config);
    LoadedBundle b = load_bundle(a.bundle, overrides);
    out.config = std::move(b.config);
    out.model = b.model;
    return out;
  }
  if (a.checkpoint.empty() && config.empty()) throw ConfigError("name a model: --checkpoint CKPT or --bundle DIR");
  if (!a.checkpoint.empty()) out.checkpoint = resolve_checkpoint(a.checkpoint);
  if (config.empty()) config = config_of_checkpoint(out.checkpoint);
  out.config = resolve_experiment(config, overrides);
  if (out.config.config.run.threads > 0) configure_threads(out.config.config.run.threads);
  out.model = load_trained_model(out.config.config, out.checkpoint);
  return out;
}

std::string default_output_dir(const ModelSourceArgs& src, const LoadedModel& m, const std::string& what) {
  if (!src.bundle.empty()) return (fs::path(src.bundle) / what).string();
  if (m.checkpoint.empty()) return what;
  const fs::path ck(m.checkpoint);
  return (ck.parent_path().parent_path() / what / ck.filename()).string();
}

const std::vector<EvalSet>& sets_of_split(CrossViewDataset& data, const std::string& split) {
  if (split == "eval") return data.eval_sets();
  if (split != "val") throw ConfigError("--split: eval or val, not '" + split + "'");
  if (data.validation_sets().empty())
    throw ConfigError(
        "--split val: the dataset holds no places out (set data.val_places to a number of training places)");
  return data.validation_sets();
}

std::shared_ptr<CrossViewDataset> dataset_of(const ExperimentConfig& cfg) {
  if (!cfg.data.enabled())
    throw ConfigError("the config has no `data:` section (pass data.root=... and data.type=...)");
  BuildContext ctx;
  return build_component<DatasetFamily>(cfg.data, ctx);
}

}  // namespace dul::apps
