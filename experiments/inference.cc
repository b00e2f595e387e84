#include "experiments/inference.h"

#include <algorithm>
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <torch/torch.h>

#include "core/error.h"
#include "core/io/tensor_io.h"
#include "core/registry/build_context.h"
#include "core/runtime/log.h"
#include "core/runtime/rng.h"
#include "core/runtime/runtime.h"
#include "core/train/checkpoint.h"
#include "core/train/ema.h"
#include "modules/weights.h"

namespace fs = std::filesystem;

namespace dul {

std::string resolve_checkpoint(const std::string& path) {
  const fs::path p(path);
  if (!fs::exists(p)) throw Error(path + ": no such checkpoint");
  if (fs::is_regular_file(p)) return p.parent_path().string();
  if (fs::exists(p / "model.safetensors")) return p.string();
  if (fs::is_directory(p / "checkpoints")) {
    const auto all = list_checkpoints((p / "checkpoints").string());
    if (all.empty()) throw Error(path + ": the run has no complete checkpoint yet");
    return all.back();
  }
  // <output_dir>/<name>/: its newest run (timestamped folder names sort in time order).
  std::vector<fs::path> runs;
  for (const auto& e : fs::directory_iterator(p))
    if (e.is_directory() && fs::is_directory(e.path() / "checkpoints")) runs.push_back(e.path());
  std::sort(runs.begin(), runs.end());
  if (!runs.empty()) return resolve_checkpoint(runs.back().string());
  throw Error(path +
              ": neither a checkpoint (no model.safetensors), a run folder (no checkpoints/) nor a folder of runs");
}

std::string config_of_checkpoint(const std::string& checkpoint) {
  const fs::path p = fs::path(resolve_checkpoint(checkpoint)) / ".." / ".." / "config.yaml";
  if (!fs::exists(p))
    throw Error(checkpoint + ": no run config beside this checkpoint (" + p.lexically_normal().string() +
                "); give the config as the first argument, e.g. dul eval CFG.yaml --checkpoint ...");
  return p.lexically_normal().string();
}

DiffusionUavLoc build_model(const ExperimentConfig& cfg, c10::Device device) {
  torch::manual_seed(derive_seed(static_cast<uint64_t>(cfg.run.seed), 0x30de1, 0));
  BuildContext ctx;
  ctx.device = device.str();
  DiffusionUavLoc model(cfg.model, ctx);
  model->to(device);
  return model;
}

DiffusionUavLoc load_trained_model(const ExperimentConfig& cfg, const std::string& checkpoint) {
  const c10::Device device = resolve_device(cfg.run.device);
  DiffusionUavLoc model = build_model(cfg, device);
  if (!checkpoint.empty()) {
    const std::string dir = resolve_checkpoint(checkpoint);
    const std::string file = (fs::path(dir) / "model.safetensors").string();
    if (fs::exists(fs::path(dir) / "state.json"))
      verify_checkpoint_file(dir, "model.safetensors", read_checkpoint_state(dir));
    else
      spdlog::warn("{}: a weights file without a checkpoint's state.json; loaded unverified", file);
    std::map<std::string, torch::Tensor> mine;
    for (auto& [n, t] : state_dict(*model)) mine["model." + n] = t;
    const SafetensorsFile f = SafetensorsFile::open(file);
    // train.ema's averages (ema.model.*) stand in for the raw weights they shadow.
    std::map<std::string, const TensorInfo*> averages;
    if (cfg.train.ema.evaluate)
      for (const auto& info : f.tensors())
        if (info.name.rfind(std::string(kEmaPrefix) + "model.", 0) == 0)
          averages[info.name.substr(std::string(kEmaPrefix).size())] = &info;
    torch::NoGradGuard ng;
    int64_t loaded = 0;
    for (const auto& info : f.tensors()) {
      if (info.name.rfind("model.", 0) != 0) continue;  // loss terms' own parameters, the averages
      auto it = mine.find(info.name);
      if (it == mine.end()) throw FormatError(file + ": '" + info.name + "' is not a tensor of the configured model");
      const auto avg = averages.find(info.name);
      torch::Tensor t = read_tensor(f, avg == averages.end() ? info : *avg->second);
      if (t.sizes() != it->second.sizes())
        throw FormatError(file + ": '" + info.name + "' has shape " + shape_string(t.sizes()) + ", the model " +
                          shape_string(it->second.sizes()));
      if (t.is_floating_point() && !torch::isfinite(t).all().item<bool>())
        throw FormatError(file + ": tensor '" + info.name + "' holds NaN or Inf");
      it->second.copy_(t);
      ++loaded;
    }
    spdlog::info("loaded {} tensors from {}{}", loaded, file,
                 averages.empty() ? "" : fmt::format(" ({} of them train.ema's averages)", averages.size()));
  }
  model->clear_prompt_cache();
  model->eval();
  return model;
}

}  // namespace dul
