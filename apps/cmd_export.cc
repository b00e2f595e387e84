// dul export CKPT --out DIR [--config CFG.yaml] [--merge-lora] [key=value ...]
// An inference bundle (experiments/bundle.h): the tensors descriptors need, the resolved config,
// bundle.json and a README of the key layout.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apps/cmd_export.h"
#include "core/config/yaml_io.h"
#include "experiments/bundle.h"
#include "experiments/inference.h"

namespace dul::apps {

Runner setup_export(CLI::App& sub) {
  struct Args {
    std::string checkpoint, out, config;
    std::vector<std::string> overrides;
    bool merge_lora = false;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("checkpoint", a->checkpoint,
                 "a checkpoint folder, its model.safetensors, or a run folder (its newest)")
      ->required();
  sub.add_option("overrides", a->overrides, "key.path=value overrides of the config");
  sub.add_option("--out", a->out, "the bundle's folder")->required();
  sub.add_option("--config", a->config, "the experiment config (default: the checkpoint's run config)");
  sub.add_flag("--merge-lora", a->merge_lora,
               "fold the LoRA adapters into the ControlNet weights (else lora.safetensors beside)");
  return [a] {
    const std::string ck = resolve_checkpoint(a->checkpoint);
    const ResolvedConfig rc =
        resolve_experiment(a->config.empty() ? config_of_checkpoint(ck) : a->config, a->overrides);
    DiffusionUavLoc model = load_trained_model(rc.config, ck);
    export_bundle(model, rc.config, emit_yaml(rc.resolved()), a->out, a->merge_lora);
    fmt::print("bundle: {} (from {})\n", a->out, ck);
    return 0;
  };
}

const CommandSetup kExportSetup("export", setup_export, Reach::TorchOnly);

}  // namespace dul::apps
