#include "experiments/stand_in_weights.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <tuple>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/rng.h"
#include "core/runtime.h"
#include "core/stopwatch.h"
#include "core/tensor_io.h"
#include "datasets/cross_view_dataset.h"
#include "datasets/sample_reader.h"
#include "datasets/transforms.h"
#include "experiments/inference.h"
#include "modules/weights.h"

namespace fs = std::filesystem;

namespace dul {

namespace {

// One training image: a drone or a satellite view of a training place, augmented as training does.
struct ImageSource {
  const DroneItem* drone = nullptr;
  const SatelliteItem* satellite = nullptr;
};

torch::Tensor read_view(const SampleReader& reader, const ImageSource& s, uint64_t seed) {
  if (s.drone) {
    auto d = reader.drone(*s.drone, seed, true);
    return d ? d->image : torch::Tensor();
  }
  auto v = reader.satellite(*s.satellite, seed, true);
  return v ? v->image : torch::Tensor();
}

// [B, C, H, W] resized (bilinear) to size x size.
torch::Tensor resized(const torch::Tensor& x, int64_t size) {
  if (x.size(2) == size && x.size(3) == size) return x;
  namespace F = torch::nn::functional;
  return F::interpolate(x, F::InterpolateFuncOptions().size(std::vector<int64_t>{size, size}).mode(torch::kBilinear).align_corners(false));
}

// The sidecar of a finished file trained with `settings`, or null (absent, unreadable, or made
// with other settings: then it is trained again).
nlohmann::json finished(const std::string& weights, const std::string& info, const nlohmann::json& settings) {
  if (!fs::exists(weights) || !fs::exists(info)) return nullptr;
  std::ifstream in(info);
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("settings", nlohmann::json()) != settings) return nullptr;
  return j;
}

// Cosine decay after a 20-step warm-up, set on every group of `opt`.
void set_lr(torch::optim::Adam& opt, double base, int64_t step, int64_t steps) {
  const double warm = std::min(1.0, static_cast<double>(step + 1) / 20.0);
  const double lr = base * warm * 0.5 * (1 + std::cos(3.14159265358979 * static_cast<double>(step) / static_cast<double>(steps)));
  for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

// Means of the first and the last tenth of a loss curve.
std::pair<double, double> ends(const std::vector<double>& v) {
  const size_t n = std::max<size_t>(1, v.size() / 10);
  double first = 0, last = 0;
  for (size_t i = 0; i < n; ++i) {
    first += v[i] / static_cast<double>(n);
    last += v[v.size() - 1 - i] / static_cast<double>(n);
  }
  return {first, last};
}

// Every parameter and buffer of `m` under its own name (what load_weights reads back).
void save_module(torch::nn::Module& m, const std::string& path, const std::string& producer) {
  NamedTensors tensors;
  for (const auto& p : m.named_parameters()) tensors.emplace_back(p.key(), p.value().detach());
  for (const auto& b : m.named_buffers()) tensors.emplace_back(b.key(), b.value());
  save_safetensors(path, tensors, {{"producer", producer}});
}

// The eight flips and rotations of a batch [B, C, H, W]: [8 B, C, H, W], variant-major.
torch::Tensor dihedral_variants(const torch::Tensor& x) {
  std::vector<torch::Tensor> out;
  for (int64_t k = 0; k < 8; ++k) {
    torch::Tensor t = torch::rot90(x, k % 4, {2, 3});
    out.push_back(k >= 4 ? t.flip({3}) : t);
  }
  return torch::cat(out);
}

torch::Tensor read_batch(const SampleReader& reader, const std::vector<ImageSource>& pool, Rng& rng, int64_t n,
                         int64_t size) {
  std::vector<torch::Tensor> xs;
  while (static_cast<int64_t>(xs.size()) < n) {
    const auto& s = pool[static_cast<size_t>(rng.next() % pool.size())];
    torch::Tensor x = read_view(reader, s, rng.next());
    if (!x.defined()) continue;  // skipped as on_bad_sample says (and counted there)
    // Drone and satellite views may differ in size: the VAE sees both at the satellite size.
    xs.push_back(resized(x.unsqueeze(0), size).squeeze(0));
  }
  return torch::stack(xs);
}

}  // namespace

VaePretrainResult pretrain_vae(const ExperimentConfig& cfg, const VaePretrainOptions& o, const std::string& out_dir) {
  const auto t0 = SteadyClock::now();
  VaePretrainResult res;
  res.weights = (fs::path(out_dir) / "vae.safetensors").string();
  const std::string info = (fs::path(out_dir) / "vae.json").string();
  BuildContext ctx;
  auto data = build_component<DatasetFamily>(cfg.data, ctx);
  const int64_t size = data->options().transform.satellite.size;
  const nlohmann::json settings = {{"steps", o.steps}, {"batch_size", o.batch_size}, {"lr", o.lr}, {"kl_weight", o.kl_weight},
                                    {"seed", cfg.run.seed}, {"size", size}};
  if (const nlohmann::json j = finished(res.weights, info, settings); !j.is_null()) {
    res.scaling_factor = j.at("scaling_factor").get<double>();
    res.l1_first = j.value("l1_first", 0.0);
    res.l1_last = j.value("l1_last", 0.0);
    res.reused = true;
    return res;
  }
  if (o.steps < 1 || o.batch_size < 1) throw Error("vae pre-training: steps and batch_size must be >= 1");
  fs::create_directories(out_dir);

  std::vector<ImageSource> pool;
  for (const auto& d : data->train_drone()) pool.push_back({&d, nullptr});
  for (const auto& s : data->train_satellite()) pool.push_back({nullptr, &s});
  if (pool.empty()) throw Error("vae pre-training: the dataset at " + data->options().root + " has no training images");
  const SampleReader reader(data->options().transform, data->options().on_bad_sample, &data->bad_samples(), false);

  const c10::Device device = resolve_device(cfg.run.device);
  DiffusionUavLoc model = build_model(cfg, device);
  Vae vae = model->vae;
  for (auto& p : vae->parameters()) p.set_requires_grad(true);
  torch::optim::Adam opt(vae->parameters(), torch::optim::AdamOptions(o.lr));
  Rng rng(derive_seed(static_cast<uint64_t>(cfg.run.seed), 0x7661652d70726574ULL /* "vae-pret" */, 0));
  auto gen = at::detail::createCPUGenerator(static_cast<uint64_t>(cfg.run.seed) + 17);

  std::vector<double> l1s;
  {
    Progress bar("vae pre-training", o.steps);
    for (int64_t step = 0; step < o.steps; ++step) {
      set_lr(opt, o.lr, step, o.steps);
      const torch::Tensor x = read_batch(reader, pool, rng, o.batch_size, size).to(device);
      const Posterior post = vae->encode(x);
      const torch::Tensor eps = at::randn(post.mean.sizes(), gen, post.mean.options().device(torch::kCPU)).to(device);
      const torch::Tensor z = post.mean + torch::exp(0.5 * post.logvar) * eps;
      const torch::Tensor l1 = (vae->decode(z) - x).abs().mean();
      const torch::Tensor kl = 0.5 * (post.mean.pow(2) + post.logvar.exp() - 1 - post.logvar).mean();
      const torch::Tensor loss = l1 + o.kl_weight * kl;
      opt.zero_grad();
      loss.backward();
      opt.step();
      l1s.push_back(l1.item<double>());
      bar.set_values({{"l1", l1s.back()}, {"kl", kl.item<double>()}});
      bar.advance();
    }
  }
  std::tie(res.l1_first, res.l1_last) = ends(l1s);

  // The scaling factor, as SD's 0.18215 was found: unit variance of the scaled latents.
  {
    torch::NoGradGuard ng;
    std::vector<torch::Tensor> means;
    for (int64_t n = 0; n < o.scale_samples; n += o.batch_size)
      means.push_back(vae->encode(read_batch(reader, pool, rng, std::min(o.batch_size, o.scale_samples - n), size).to(device)).mean);
    res.scaling_factor = 1.0 / torch::cat(means).std().item<double>();
  }
  for (auto& p : vae->parameters()) p.set_requires_grad(false);

  save_module(*vae, res.weights, "dul vae pre-training");
  res.seconds = seconds_since(t0);
  const nlohmann::json j = {{"scaling_factor", res.scaling_factor}, {"l1_first", res.l1_first}, {"l1_last", res.l1_last},
       {"settings", settings},  {"seconds", res.seconds}};
  write_file_atomic(info, j.dump(2) + "\n");  // written last: its presence marks a finished file
  spdlog::info("vae pre-training: {} steps in {:.0f} s, L1 {:.4f} -> {:.4f}, scaling factor {:.4f}", o.steps, res.seconds,
               res.l1_first, res.l1_last, res.scaling_factor);
  return res;
}

PromptEncoderPretrainResult pretrain_prompt_encoder(const ExperimentConfig& cfg, const PromptEncoderPretrainOptions& o,
                                                    const std::string& out_dir) {
  const auto t0 = SteadyClock::now();
  PromptEncoderPretrainResult res;
  res.weights = (fs::path(out_dir) / "prompt_encoder.safetensors").string();
  res.probe = (fs::path(out_dir) / "prompt_encoder_probe.safetensors").string();
  const std::string info = (fs::path(out_dir) / "prompt_encoder.json").string();
  const ConfigNode* vae_weights = cfg.model.vae.options.find("weights");
  // It learns from the prompts too: other prompts (dul demo --colmap) train it again.
  const ConfigNode* prompts_root = cfg.data.options.find("prompts_root");
  BuildContext ctx;
  auto data = build_component<DatasetFamily>(cfg.data, ctx);
  const TransformOptions& tr = data->options().transform;
  const nlohmann::json settings = {{"steps", o.steps},
                                   {"batch_size", o.batch_size},
                                   {"lr", o.lr},
                                   {"seed", cfg.run.seed},
                                   {"vae", vae_weights ? vae_weights->text() : ""},
                                   {"prompts", prompts_root ? prompts_root->text() : ""},
                                   {"prompt_size", tr.prompt.size},
                                   {"satellite_size", tr.satellite.size},
                                   {"uav_images", o.uav_images}};
  if (const nlohmann::json j = finished(res.weights, info, settings); !j.is_null() && fs::exists(res.probe)) {
    res.mse_first = j.value("mse_first", 0.0);
    res.mse_last = j.value("mse_last", 0.0);
    res.reused = true;
    return res;
  }
  if (o.steps < 1) throw Error("prompt encoder pre-training: steps must be >= 1");
  fs::create_directories(out_dir);

  // The training places' satellites and prompts, read once (synthetic worlds are small).
  const SampleReader reader(tr, data->options().on_bad_sample, &data->bad_samples(), false);
  std::vector<torch::Tensor> images;
  for (const auto& sat : data->train_satellite())
    if (auto v = reader.satellite(sat, 0, false)) images.push_back(resized(v->image.unsqueeze(0), tr.prompt.size).squeeze(0));
  // An image as the reader reads prompts (no augmentation: dihedral_variants() below).
  auto as_prompt = [&](const std::string& path) {
    return image_to_tensor(apply_geometry(read_image(path, cv::IMREAD_COLOR), tr.prompt, GeometricDraw{}, false, tr.prompt.interpolation),
                           tr.prompt);
  };
  std::set<std::string> prompts;
  for (const auto& d : data->train_drone())
    if (!d.prompt.empty()) prompts.insert(d.prompt);
  for (const auto& p : prompts) images.push_back(as_prompt(p));
  if (o.uav_images)
    for (const auto& d : data->train_drone()) images.push_back(as_prompt(d.image));
  if (images.empty()) throw Error("prompt encoder pre-training: the dataset at " + data->options().root + " has no training images");
  // Every image under the eight flips and rotations, and the frozen VAE's latent of each, once:
  // the targets do not change, and encoding them at every step cost most of its time.
  const torch::Tensor pool = dihedral_variants(torch::stack(images));

  const c10::Device device = resolve_device(cfg.run.device);
  DiffusionUavLoc model = build_model(cfg, device);
  ResNet18 enc = model->prompt_encoder;
  if (enc.is_empty()) throw Error("prompt encoder pre-training: the model has no prompt encoder (text-prompt ablation?)");
  Vae vae = model->vae;
  const double sf = vae->config().scaling_factor;
  const int64_t feat_res = tr.prompt.size / 32, lat_res = tr.satellite.size / vae->config().downscale();
  if (feat_res < 1 || lat_res % feat_res != 0)
    throw Error(fmt::format("prompt encoder pre-training: a {} px prompt gives a {}x{} feature map, which does not divide the "
                            "{}x{} latent of a {} px satellite",
                            tr.prompt.size, feat_res, feat_res, lat_res, lat_res, tr.satellite.size));
  const int64_t up = lat_res / feat_res, lc = vae->config().latent_channels;
  torch::Tensor targets;
  {
    torch::NoGradGuard ng;
    std::vector<torch::Tensor> chunks;
    for (int64_t i = 0; i < pool.size(0); i += 64)
      chunks.push_back(vae->encode(resized(pool.slice(0, i, std::min(i + 64, pool.size(0))).to(device), tr.satellite.size)).mean * sf);
    targets = torch::cat(chunks);
  }
  torch::nn::Conv2d head(torch::nn::Conv2dOptions(enc->feature_dim(), lc * up * up, 1));
  head->to(device);
  for (auto& p : enc->parameters()) p.set_requires_grad(true);
  enc->frozen = false;
  enc->train(true);
  std::vector<torch::Tensor> params = enc->parameters();
  for (auto& p : head->parameters()) params.push_back(p);
  torch::optim::Adam opt(params, torch::optim::AdamOptions(o.lr));
  Rng rng(derive_seed(static_cast<uint64_t>(cfg.run.seed), 0x70726f6d70742d70ULL /* "prompt-p" */, 0));

  std::vector<double> mses;
  {
    Progress bar("prompt encoder pre-training", o.steps);
    for (int64_t step = 0; step < o.steps; ++step) {
      set_lr(opt, o.lr, step, o.steps);
      std::vector<int64_t> idx;
      for (int64_t i = 0; i < o.batch_size; ++i) idx.push_back(static_cast<int64_t>(rng.next() % static_cast<uint64_t>(pool.size(0))));
      const torch::Tensor sel = torch::tensor(idx);
      const torch::Tensor x = pool.index_select(0, sel).to(device);
      const torch::Tensor target = targets.index_select(0, sel.to(device));
      const torch::Tensor pred = torch::pixel_shuffle(head(enc->forward(x).spatial), up);
      const torch::Tensor mse = (pred - target).pow(2).mean();
      opt.zero_grad();
      mse.backward();
      opt.step();
      mses.push_back(mse.item<double>());
      bar.set_values({{"mse", mses.back()}});
      bar.advance();
    }
  }
  std::tie(res.mse_first, res.mse_last) = ends(mses);
  enc->train(false);

  // How well it generalises: the evaluation places' prompts (never trained on), their predicted
  // latent against their satellite's, as MSE and as prompt->satellite R@1 over those places.
  {
    torch::NoGradGuard ng;
    std::map<std::string, std::string> prompt_of;
    std::map<std::string, const SatelliteItem*> sat_of;
    for (const auto& set : data->eval_sets()) {
      for (const auto& d : set.query_drone)
        if (!d.prompt.empty()) prompt_of[d.place] = d.prompt;
      for (const auto& g : set.gallery_satellite) sat_of[g.place] = &g;
    }
    std::vector<torch::Tensor> ps, ss;
    for (const auto& [place, prompt] : prompt_of) {
      auto it = sat_of.find(place);
      if (it == sat_of.end()) continue;
      auto v = reader.satellite(*it->second, 0, false);
      if (!v) continue;
      ps.push_back(as_prompt(prompt));
      ss.push_back(resized(v->image.unsqueeze(0), tr.satellite.size).squeeze(0));
    }
    if (!ps.empty()) {
      const torch::Tensor pred = torch::pixel_shuffle(head(enc->forward(torch::stack(ps).to(device)).spatial), up);
      const torch::Tensor target = vae->encode(torch::stack(ss).to(device)).mean * sf;
      res.heldout_mse = (pred - target).pow(2).mean().item<double>();
      namespace F = torch::nn::functional;
      const auto unit = F::NormalizeFuncOptions().dim(1);
      const torch::Tensor sim = torch::mm(F::normalize(pred.flatten(1), unit), F::normalize(target.flatten(1), unit).t());
      const torch::Tensor hit = sim.argmax(1).eq(torch::arange(sim.size(0), sim.options().dtype(torch::kLong)));
      res.heldout_r1 = 100.0 * hit.to(torch::kDouble).mean().item<double>();
      res.heldout_places = static_cast<int64_t>(ps.size());
    }
  }
  save_module(*enc, res.weights, "dul prompt encoder pre-training");
  save_module(*head, res.probe, "dul prompt encoder pre-training (probe)");
  res.seconds = seconds_since(t0);
  const nlohmann::json j = {{"mse_first", res.mse_first}, {"mse_last", res.mse_last},   {"heldout_mse", res.heldout_mse},
                            {"heldout_r1", res.heldout_r1}, {"heldout_places", res.heldout_places}, {"settings", settings},
                            {"seconds", res.seconds}};
  write_file_atomic(info, j.dump(2) + "\n");
  spdlog::info("prompt encoder pre-training: {} steps in {:.0f} s, latent MSE {:.4f} -> {:.4f}; on {} evaluation places' "
               "prompts: MSE {:.4f}, prompt->satellite R@1 {:.2f}",
               o.steps, res.seconds, res.mse_first, res.mse_last, res.heldout_places, res.heldout_mse, res.heldout_r1);
  return res;
}

PromptEncoderProbe load_prompt_encoder_probe(const std::string& out_dir, int64_t latent_channels) {
  const std::string path = (fs::path(out_dir) / "prompt_encoder_probe.safetensors").string();
  const NamedTensors t = load_safetensors(path);
  auto weight = std::find_if(t.begin(), t.end(), [](const auto& e) { return e.first == "weight"; });
  if (weight == t.end() || weight->second.dim() != 4) throw FormatError(path + ": no 4-d tensor 'weight' (a 1x1 convolution)");
  const int64_t out = weight->second.size(0), in = weight->second.size(1);
  const auto up = static_cast<int64_t>(std::lround(std::sqrt(static_cast<double>(out) / static_cast<double>(latent_channels))));
  if (up < 1 || up * up * latent_channels != out)
    throw FormatError(fmt::format("{}: {} output channels are not {} latent channels times a square", path, out, latent_channels));
  PromptEncoderProbe p;
  p.conv = torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 1));
  load_weights(*p.conv, path);
  p.up = up;
  return p;
}

}  // namespace dul
