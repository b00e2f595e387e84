#include "experiments/stand_in_common.h"

#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "core/config/fields.h"
#include "core/error.h"
#include "core/io/tensor_io.h"
#include "core/train/signals.h"

namespace fs = std::filesystem;

namespace dul {

nlohmann::json finished_stand_in(const std::string& weights, const std::string& info, const nlohmann::json& settings) {
  if (!fs::exists(weights) || !fs::exists(info)) return nullptr;
  std::ifstream in(info);
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("settings", nlohmann::json()) != settings) return nullptr;
  return j;
}

LoopSetup stand_in_loop(int64_t steps, double lr, const std::string& device, const std::string& run_dir,
                        const nlohmann::json& settings) {
  LoopSetup s;
  s.options.epochs = 1;
  s.options.max_steps = steps;
  s.options.clip_grad_norm = 0;
  s.optimizer = ComponentConfig("optimizer", "adam");
  s.optimizer.options.set("lr", Field<double>::write(lr));
  s.scheduler = ComponentConfig("scheduler", "ramp_cosine");
  for (const char* t : {"lr_schedule", "checkpoint", "logger", "tensorboard"}) s.hooks.items.emplace_back("hook", t);
  ComponentConfig& ckpt = s.hooks.items[1];
  ckpt.options.set("every_steps", Field<int64_t>::write(std::max<int64_t>(1, steps / 5)));
  ckpt.options.set("every_epochs", Field<int64_t>::write(0));
  ckpt.options.set("keep_last", Field<int64_t>::write(1));
  s.hooks.items[3].options.set("image_every_steps", Field<int64_t>::write(0));
  s.device = device;
  s.folder.base = run_dir;
  s.folder.fixed = true;
  s.folder.resume = "auto";
  s.folder.config_yaml = settings.dump(2) + "\n";
  s.folder.command_line = "stand-in pre-training";
  // A folder left by other settings holds nothing to resume: it starts afresh.
  const fs::path cfg = fs::path(run_dir) / "config.yaml";
  if (fs::exists(cfg)) {
    std::ifstream in(cfg);
    const std::string old((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (old != s.folder.config_yaml) fs::remove_all(run_dir);
  }
  return s;
}

void run_stand_in(TrainTask& task, const LoopSetup& setup) {
  const TrainResult r = run_loop(task, setup);
  if (!r.completed)
    throw Stopped(
        r.signal,
        fmt::format(
            "{}: stopped by signal {} after step {}; its checkpoint is in {}: run the same command again to resume",
            task.name(), r.signal, r.state.step, r.run_dir));
}

std::pair<double, double> curve_ends(const std::vector<double>& v) {
  const size_t n = std::max<size_t>(1, v.size() / 10);
  double first = 0, last = 0;
  if (v.empty()) return {first, last};
  for (size_t i = 0; i < n; ++i) {
    first += v[i] / static_cast<double>(n);
    last += v[v.size() - 1 - i] / static_cast<double>(n);
  }
  return {first, last};
}

void save_module(torch::nn::Module& m, const std::string& path, const std::string& producer) {
  NamedTensors tensors;
  for (const auto& p : m.named_parameters()) tensors.emplace_back(p.key(), p.value().detach());
  for (const auto& b : m.named_buffers()) tensors.emplace_back(b.key(), b.value());
  save_safetensors(path, tensors, {{"producer", producer}});
}

torch::Tensor resized(const torch::Tensor& x, int64_t size) {
  if (x.size(2) == size && x.size(3) == size) return x;
  namespace F = torch::nn::functional;
  return F::interpolate(
      x,
      F::InterpolateFuncOptions().size(std::vector<int64_t>{size, size}).mode(torch::kBilinear).align_corners(false));
}

torch::Tensor dihedral_variants(const torch::Tensor& x) {
  std::vector<torch::Tensor> out;
  for (int64_t k = 0; k < 8; ++k) {
    torch::Tensor t = torch::rot90(x, k % 4, {2, 3});
    out.push_back(k >= 4 ? t.flip({3}) : t);
  }
  return torch::cat(out);
}

nlohmann::json rng_to_json(const Rng& r) { return r.state(); }

void rng_from_json(const nlohmann::json& j, Rng& r) { r.set_state(j.get<std::array<uint64_t, 4>>()); }

nlohmann::json generator_to_json(const at::Generator& g) {
  const torch::Tensor s = g.get_state().contiguous();
  const auto* p = s.data_ptr<uint8_t>();
  return std::vector<uint8_t>(p, p + s.numel());
}

void generator_from_json(const nlohmann::json& j, at::Generator& g) {
  const auto bytes = j.get<std::vector<uint8_t>>();
  g.set_state(torch::from_blob(const_cast<uint8_t*>(bytes.data()), {static_cast<int64_t>(bytes.size())}, torch::kUInt8)
                  .clone());
}

}  // namespace dul
