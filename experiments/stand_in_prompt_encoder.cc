// The prompt encoder's stand-in (experiments/stand_in_weights.h) as a task of the generic loop.
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/io/image_io.h"
#include "core/registry/build_context.h"
#include "core/runtime/log.h"
#include "core/runtime/rng.h"
#include "core/runtime/stopwatch.h"
#include "datasets/transforms.h"
#include "experiments/inference.h"
#include "experiments/stand_in_common.h"
#include "experiments/stand_in_weights.h"
#include "modules/weights.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

// The ResNet-18 and a 1x1 conv + pixel shuffle (the probe) learn VAE(x) from the encoder's
// last feature map; MSE on the scaled latents. Every image and its latent target are made
// once at setup (the VAE is frozen); a step draws its batch from its own stream, which
// checkpoint_state() keeps.
class PromptEncoderTask final : public TrainTask {
 public:
  PromptEncoderTask(const ExperimentConfig& cfg, const PromptEncoderPretrainOptions& o,
                    std::shared_ptr<CrossViewDataset> data)
      : cfg_(cfg),
        o_(o),
        data_(std::move(data)),
        tr_(data_->options().transform),
        reader_(tr_, data_->options().on_bad_sample, &data_->bad_samples(), false),
        rng_(derive_seed(static_cast<uint64_t>(cfg.run.seed), 0x70726f6d70742d70ULL /* "prompt-p" */, 0)) {}

  std::string name() const override { return "prompt encoder pre-training"; }
  void setup(const TaskContext& ctx) override;
  ParamGroups param_groups() override {
    std::vector<torch::Tensor> params = enc_->parameters();
    for (auto& p : head_->parameters()) params.push_back(p);
    return {{"prompt_encoder", params, 1.0, true}};
  }
  NamedTensors checkpoint_tensors() const override {
    NamedTensors out;
    for (const auto& p : enc_->named_parameters()) out.emplace_back("prompt_encoder." + p.key(), p.value());
    for (const auto& b : enc_->named_buffers()) out.emplace_back("prompt_encoder." + b.key(), b.value());
    for (const auto& p : head_->named_parameters()) out.emplace_back("probe." + p.key(), p.value());
    return out;
  }
  nlohmann::json checkpoint_state() const override { return {{"batches", rng_to_json(rng_)}, {"mse", mses_}}; }
  void restore_state(const nlohmann::json& s) override {
    rng_from_json(s.at("batches"), rng_);
    mses_ = s.at("mse").get<std::vector<double>>();
  }
  int64_t batches_per_epoch() const override { return o_.steps; }
  void start_epoch(int64_t, int64_t) override {}
  int64_t fetch(int64_t n) override {
    std::vector<int64_t> idx;
    for (int64_t i = 0; i < o_.batch_size; ++i)
      idx.push_back(static_cast<int64_t>(rng_.next() % static_cast<uint64_t>(pool_.size(0))));
    sel_ = torch::tensor(idx);
    return n;
  }
  MicroLoss forward(int64_t, int64_t, bool) override {
    const torch::Tensor x = pool_.index_select(0, sel_).to(device_);
    const torch::Tensor target = targets_.index_select(0, sel_.to(device_));
    const torch::Tensor mse = (predict(x) - target).pow(2).mean();
    mses_.push_back(mse.item<double>());
    MicroLoss l;
    l.total = mse;
    l.terms = {{"mse", mse}};
    l.samples = x.size(0);
    return l;
  }
  void finish(bool) override { enc_->train(false); }

  // Evaluation places' prompts (never trained on): their predicted latent against their
  // satellite's, as MSE and as prompt->satellite R@1 over those places.
  void held_out(PromptEncoderPretrainResult& res);
  void save(const PromptEncoderPretrainResult& res) {
    save_module(*enc_, res.weights, "dul prompt encoder pre-training");
    save_module(*head_, res.probe, "dul prompt encoder pre-training (probe)");
  }
  const std::vector<double>& mses() const { return mses_; }

 private:
  torch::Tensor predict(const torch::Tensor& x) { return torch::pixel_shuffle(head_(enc_->forward(x).spatial), up_); }
  // An image as the reader reads prompts (no augmentation: dihedral_variants() does that).
  torch::Tensor as_prompt(const std::string& path) const {
    return image_to_tensor(apply_geometry(read_image(path, cv::IMREAD_COLOR), tr_.prompt, GeometricDraw{}, false,
                                          tr_.prompt.interpolation),
                           tr_.prompt);
  }

  const ExperimentConfig& cfg_;
  const PromptEncoderPretrainOptions& o_;
  std::shared_ptr<CrossViewDataset> data_;
  const TransformOptions& tr_;
  const SampleReader reader_;
  Rng rng_;
  c10::Device device_{c10::kCPU};
  torch::Tensor pool_, targets_, sel_;
  std::shared_ptr<PromptEncoderRole> enc_;
  std::shared_ptr<VaeRole> vae_;
  torch::nn::Conv2d head_{nullptr};
  int64_t up_ = 1;
  std::vector<double> mses_;
};

void PromptEncoderTask::setup(const TaskContext& ctx) {
  device_ = ctx.device;
  // The training places' satellites and prompts, read once (synthetic worlds are small).
  std::vector<torch::Tensor> images;
  for (const auto& sat : data_->train_satellite())
    if (auto v = reader_.satellite(sat, 0, false))
      images.push_back(resized(v->image.unsqueeze(0), tr_.prompt.size).squeeze(0));
  std::set<std::string> prompts;
  for (const auto& d : data_->train_drone())
    if (!d.prompt.empty()) prompts.insert(d.prompt);
  for (const auto& p : prompts) images.push_back(as_prompt(p));
  if (o_.uav_images)
    for (const auto& d : data_->train_drone()) images.push_back(as_prompt(d.image));
  if (images.empty())
    throw Error("prompt encoder pre-training: the dataset at " + data_->options().root + " has no training images");
  // Every image under the eight flips and rotations, and the frozen VAE's latent of each, once:
  // the targets do not change, and encoding them at every step cost most of its time.
  pool_ = dihedral_variants(torch::stack(images));

  DiffusionUavLoc model = build_model(cfg_, device_);
  enc_ = model->prompt_encoder;
  if (!enc_) throw Error("prompt encoder pre-training: the model has no prompt encoder (text-prompt ablation?)");
  vae_ = model->vae;
  const double sf = vae_->config().scaling_factor;
  const int64_t feat_res = tr_.prompt.size / 32, lat_res = tr_.satellite.size / vae_->config().downscale();
  if (feat_res < 1 || lat_res % feat_res != 0)
    throw Error(
        fmt::format("prompt encoder pre-training: a {} px prompt gives a {}x{} feature map, which does not divide the "
                    "{}x{} latent of a {} px satellite",
                    tr_.prompt.size, feat_res, feat_res, lat_res, lat_res, tr_.satellite.size));
  up_ = lat_res / feat_res;
  const int64_t lc = vae_->config().latent_channels;
  {
    torch::NoGradGuard ng;
    std::vector<torch::Tensor> chunks;
    for (int64_t i = 0; i < pool_.size(0); i += 64)
      chunks.push_back(
          vae_->encode(resized(pool_.slice(0, i, std::min(i + 64, pool_.size(0))).to(device_), tr_.satellite.size))
              .mean *
          sf);
    targets_ = torch::cat(chunks);
  }
  head_ = torch::nn::Conv2d(torch::nn::Conv2dOptions(enc_->feature_dim(), lc * up_ * up_, 1));
  head_->to(device_);
  for (auto& p : enc_->parameters()) p.set_requires_grad(true);
  enc_->frozen = false;
  enc_->train(true);
}

void PromptEncoderTask::held_out(PromptEncoderPretrainResult& res) {
  torch::NoGradGuard ng;
  std::map<std::string, std::string> prompt_of;
  std::map<std::string, const SatelliteItem*> sat_of;
  for (const auto& set : data_->eval_sets()) {
    for (const auto& d : set.query_drone)
      if (!d.prompt.empty()) prompt_of[d.place] = d.prompt;
    for (const auto& g : set.gallery_satellite) sat_of[g.place] = &g;
  }
  std::vector<torch::Tensor> ps, ss;
  for (const auto& [place, prompt] : prompt_of) {
    auto it = sat_of.find(place);
    if (it == sat_of.end()) continue;
    auto v = reader_.satellite(*it->second, 0, false);
    if (!v) continue;
    ps.push_back(as_prompt(prompt));
    ss.push_back(resized(v->image.unsqueeze(0), tr_.satellite.size).squeeze(0));
  }
  if (ps.empty()) return;
  const torch::Tensor pred = predict(torch::stack(ps).to(device_));
  const torch::Tensor target = vae_->encode(torch::stack(ss).to(device_)).mean * vae_->config().scaling_factor;
  res.heldout_mse = (pred - target).pow(2).mean().item<double>();
  namespace F = torch::nn::functional;
  const auto unit = F::NormalizeFuncOptions().dim(1);
  const torch::Tensor sim = torch::mm(F::normalize(pred.flatten(1), unit), F::normalize(target.flatten(1), unit).t());
  const torch::Tensor hit = sim.argmax(1).eq(torch::arange(sim.size(0), sim.options().dtype(torch::kLong)));
  res.heldout_r1 = 100.0 * hit.to(torch::kDouble).mean().item<double>();
  res.heldout_places = static_cast<int64_t>(ps.size());
}

}  // namespace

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
  if (const nlohmann::json j = finished_stand_in(res.weights, info, settings); !j.is_null() && fs::exists(res.probe)) {
    res.mse_first = j.value("mse_first", 0.0);
    res.mse_last = j.value("mse_last", 0.0);
    res.reused = true;
    return res;
  }
  if (o.steps < 1) throw Error("prompt encoder pre-training: steps must be >= 1");
  fs::create_directories(out_dir);

  PromptEncoderTask task(cfg, o, data);
  run_stand_in(task, stand_in_loop(o.steps, o.lr, cfg.run.device,
                                   (fs::path(out_dir) / "prompt_encoder-training").string(), settings));
  std::tie(res.mse_first, res.mse_last) = curve_ends(task.mses());
  task.held_out(res);
  task.save(res);
  res.seconds = seconds_since(t0);
  const nlohmann::json j = {{"mse_first", res.mse_first},
                            {"mse_last", res.mse_last},
                            {"heldout_mse", res.heldout_mse},
                            {"heldout_r1", res.heldout_r1},
                            {"heldout_places", res.heldout_places},
                            {"settings", settings},
                            {"seconds", res.seconds}};
  write_file_atomic(info, j.dump(2) + "\n");
  spdlog::info(
      "prompt encoder pre-training: {} steps in {:.0f} s, latent MSE {:.4f} -> {:.4f}; on {} evaluation places' "
      "prompts: MSE {:.4f}, prompt->satellite R@1 {:.2f}",
      o.steps, res.seconds, res.mse_first, res.mse_last, res.heldout_places, res.heldout_mse, res.heldout_r1);
  return res;
}

PromptEncoderProbe load_prompt_encoder_probe(const std::string& out_dir, int64_t latent_channels) {
  const std::string path = (fs::path(out_dir) / "prompt_encoder_probe.safetensors").string();
  const NamedTensors t = load_safetensors(path);
  auto weight = std::find_if(t.begin(), t.end(), [](const auto& e) { return e.first == "weight"; });
  if (weight == t.end() || weight->second.dim() != 4)
    throw FormatError(path + ": no 4-d tensor 'weight' (a 1x1 convolution)");
  const int64_t out = weight->second.size(0), in = weight->second.size(1);
  const auto up =
      static_cast<int64_t>(std::lround(std::sqrt(static_cast<double>(out) / static_cast<double>(latent_channels))));
  if (up < 1 || up * up * latent_channels != out)
    throw FormatError(
        fmt::format("{}: {} output channels are not {} latent channels times a square", path, out, latent_channels));
  PromptEncoderProbe p;
  p.conv = torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 1));
  load_weights(*p.conv, path);
  p.up = up;
  return p;
}

}  // namespace dul
