#include "tests/experiments/train_fixture.h"

#include <memory>

#include "core/config/component.h"
#include "core/config/loader.h"
#include "core/config/yaml_io.h"
#include "datasets/synthetic/world.h"
#include "experiments/priors_run.h"
#include "experiments/render_dataset.h"
#include "tests/test_util.h"

namespace dul::test {

const TinyWorld& tiny_world() {
  static std::unique_ptr<TempDir> dir;
  static TinyWorld w;
  if (dir) return w;
  dir = std::make_unique<TempDir>();
  w = {dir->file("world"), dir->file("prompts"), dir->file("priors")};
  auto o = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
  synth::write_world(o, w.root);
  ComponentConfig data("dataset", "university1652");
  Field<ComponentConfig>::read(parse_yaml("type: university1652\nroot: " + w.root + "\n", "t"), data, "data");
  ComponentConfig renderer("renderer", "ortho_layered");
  Field<ComponentConfig>::read(parse_yaml("type: ortho_layered\nfinish: {output_size: 64}\n", "t"), renderer, "render");
  RenderDatasetOptions ro;
  ro.out = w.prompts;
  render_dataset(data, renderer, ro);
  PriorsRunOptions po;
  po.out = w.priors;
  run_priors(dataset_prior_jobs(data),
             parse_options<PriorsConfig>(parse_yaml("semantic: ground_truth\ndepth: ground_truth\n", "t"), "priors"),
             po);
  return w;
}

std::string tiny_train_config(const std::string& output_dir) {
  const TinyWorld& w = tiny_world();
  std::string cfg =
      "_base_: builtin:configs/base.yaml\n"
      "run: {name: t, output_dir: " +
      output_dir +
      ", seed: 1, threads: 2}\n"
      "data:\n"
      "  type: university1652\n"
      "  root: " +
      w.root +
      "\n"
      "  prompts_root: " +
      w.prompts +
      "\n"
      "  priors_root: " +
      w.priors +
      "\n"
      "  transform: {drone: {size: 64}, satellite: {size: 64}, prompt: {size: 64}}\n"
      "optim: {type: adamw, lr: 2.0e-3}\n"
      "losses: {_delete_: true, latent: {kind: mse}, swt: {}}\n"
      "train: {epochs: 2, loader: {batch_size: 4, workers: 2}}\n"
      "hooks: [lr_schedule, {type: checkpoint, every_steps: 3, every_epochs: 0, keep_last: 10}, logger, tensorboard, "
      "timing]\n";
  return cfg;
}

}  // namespace dul::test
