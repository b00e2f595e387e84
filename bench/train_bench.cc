// Training step time through the real trainer (data loading, forward, backward, optimizer,
// hooks) on the tiny synthetic world: the tiny preset at 64 px (the baseline) and the sd15
// preset at 256 px, with the fraction of each step spent waiting for data. Step times come
// from the trainer's own per-step record (metrics.jsonl: data_s, compute_s); the first step of
// each run (allocator and oneDNN warm-up) is left out.
//   train_bench [--tiny-steps N] [--sd15-steps N] [--no-sd15]
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bench/bench_util.h"
#include "experiments/experiment_config.h"
#include "experiments/synthetic_data.h"
#include "experiments/trainer.h"

namespace fs = std::filesystem;
using namespace dul;

namespace {

struct StepTimes {
  double median_s = 0, data_fraction = 0;
  int steps = 0;
};

StepTimes run(const std::string& dir, const std::string& name, const std::string& yaml) {
  const std::string cfg = dir + "/" + name + ".yaml";
  std::ofstream(cfg) << yaml;
  TrainInvocation inv;
  inv.config_path = cfg;
  const TrainResult r = run_training(resolve_experiment(cfg, {}), inv);
  std::ifstream in(r.run_dir + "/metrics.jsonl");
  std::string line;
  std::vector<double> total;
  double data = 0, all = 0;
  bool first = true;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    if (!j.contains("compute_s")) continue;
    if (first) {
      first = false;
      continue;
    }
    const double d = j["data_s"].get<double>(), c = j["compute_s"].get<double>();
    total.push_back(d + c);
    data += d;
    all += d + c;
  }
  StepTimes s;
  s.steps = static_cast<int>(total.size());
  if (total.empty()) return s;
  std::sort(total.begin(), total.end());
  s.median_s = total[total.size() / 2];
  s.data_fraction = all > 0 ? data / all : 0;
  return s;
}

std::string config(const std::string& dir, const std::string& preset, int size, int batch, int steps) {
  return fmt::format(
      "_base_: builtin:configs/base.yaml\n"
      "run: {{name: {0}, output_dir: {1}/runs, seed: 0}}\n"
      "data:\n  type: university1652\n  root: {1}/world\n  prompts_root: {1}/prompts\n  priors_root: {1}/priors\n"
      "  transform: {{drone: {{size: {2}}}, satellite: {{size: {2}}}, prompt: {{size: {2}}}}}\n"
      "model: {{preset: {0}}}\n"
      "train: {{epochs: 100, max_steps: {4}, loader: {{batch_size: {3}, workers: 2}}}}\n"
      "hooks: [lr_schedule, {{type: logger, every_steps: 1}}, timing]\n",
      preset, dir, size, batch, steps + 1);
}

}  // namespace

int main(int argc, char** argv) {
  int tiny_steps = 10, sd15_steps = 2;
  bool sd15 = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--tiny-steps") && i + 1 < argc)
      tiny_steps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--sd15-steps") && i + 1 < argc)
      sd15_steps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-sd15"))
      sd15 = false;
  }
  const int threads = bench::setup_threads();
  const std::string dir = (fs::temp_directory_path() / fmt::format("dul-train-bench-{}", ::getpid())).string();
  fs::create_directories(dir);

  // The tiny world, its priors and its prompts (at the base config's 256 px), as dul demo makes them.
  const std::string tiny_cfg = config(dir, "tiny", 64, 4, tiny_steps);
  std::ofstream(dir + "/world.yaml") << tiny_cfg;
  SyntheticDataOptions so;
  so.synth = "builtin:configs/synth/tiny.yaml";
  prepare_synthetic_data(resolve_experiment(dir + "/world.yaml", {}).config, so);

  fmt::print("{} threads\n", threads);
  const StepTimes tiny = run(dir, "tiny", tiny_cfg);
  fmt::print("baseline: tiny @64, batch 4        {:8.3f} s/step  data wait {:5.1f}%  ({} steps)\n", tiny.median_s,
             100 * tiny.data_fraction, tiny.steps);
  if (sd15) {
    const StepTimes big = run(dir, "sd15", config(dir, "sd15", 256, 1, sd15_steps));
    fmt::print(
        "sd15 @256, batch 1                 {:8.3f} s/step  data wait {:5.1f}%  ({} steps)  x{:.1f} the baseline\n",
        big.median_s, 100 * big.data_fraction, big.steps, big.median_s / std::max(1e-9, tiny.median_s));
  }
  fs::remove_all(dir);
  return 0;
}
