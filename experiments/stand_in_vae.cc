// The VAE stand-in (experiments/stand_in_weights.h) as a task of the generic loop.
#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <filesystem>
#include <tuple>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/registry/build_context.h"
#include "core/runtime/log.h"
#include "core/runtime/rng.h"
#include "core/runtime/runtime.h"
#include "core/runtime/stopwatch.h"
#include "experiments/inference.h"
#include "experiments/stand_in_common.h"
#include "experiments/stand_in_weights.h"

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

//   loss = mean |D(z) - x| + kl_weight * mean KL(q(z|x) || N(0, I)),  z ~ q(z|x)
// Its random streams (the images drawn, the posterior noise) are its own and go into
// checkpoint_state(), so a resumed pre-training draws what the uninterrupted one would.
class VaeTask final : public TrainTask {
 public:
  VaeTask(const ExperimentConfig& cfg, const VaePretrainOptions& o, std::shared_ptr<CrossViewDataset> data)
      : cfg_(cfg),
        o_(o),
        data_(std::move(data)),
        size_(data_->options().transform.satellite.size),
        rng_(derive_seed(static_cast<uint64_t>(cfg.run.seed), 0x7661652d70726574ULL /* "vae-pret" */, 0)),
        gen_(at::detail::createCPUGenerator(static_cast<uint64_t>(cfg.run.seed) + 17)) {}

  std::string name() const override { return "vae pre-training"; }
  void setup(const TaskContext& ctx) override {
    device_ = ctx.device;
    for (const auto& d : data_->train_drone()) pool_.push_back({&d, nullptr});
    for (const auto& s : data_->train_satellite()) pool_.push_back({nullptr, &s});
    if (pool_.empty())
      throw Error("vae pre-training: the dataset at " + data_->options().root + " has no training images");
    reader_ = std::make_unique<SampleReader>(data_->options().transform, data_->options().on_bad_sample,
                                             &data_->bad_samples(), false);
    vae_ = build_model(cfg_, device_)->vae;
    for (auto& p : vae_->parameters()) p.set_requires_grad(true);
  }
  ParamGroups param_groups() override { return {{"vae", vae_->parameters(), 1.0, true}}; }
  NamedTensors checkpoint_tensors() const override {
    NamedTensors out;
    for (const auto& p : vae_->named_parameters()) out.emplace_back("vae." + p.key(), p.value());
    for (const auto& b : vae_->named_buffers()) out.emplace_back("vae." + b.key(), b.value());
    return out;
  }
  nlohmann::json checkpoint_state() const override {
    return {{"images", rng_to_json(rng_)}, {"noise", generator_to_json(gen_)}, {"l1", l1s_}};
  }
  void restore_state(const nlohmann::json& s) override {
    rng_from_json(s.at("images"), rng_);
    generator_from_json(s.at("noise"), gen_);
    l1s_ = s.at("l1").get<std::vector<double>>();
  }
  int64_t batches_per_epoch() const override { return o_.steps; }
  void start_epoch(int64_t, int64_t) override {}
  int64_t fetch(int64_t n) override {
    x_ = read_batch(*reader_, pool_, rng_, o_.batch_size, size_).to(device_);
    return n;
  }
  MicroLoss forward(int64_t, int64_t, bool) override {
    const Posterior post = vae_->encode(x_);
    const torch::Tensor eps = at::randn(post.mean.sizes(), gen_, post.mean.options().device(torch::kCPU)).to(device_);
    const torch::Tensor z = post.mean + torch::exp(0.5 * post.logvar) * eps;
    const torch::Tensor l1 = (vae_->decode(z) - x_).abs().mean();
    const torch::Tensor kl = 0.5 * (post.mean.pow(2) + post.logvar.exp() - 1 - post.logvar).mean();
    MicroLoss l;
    l.total = l1 + o_.kl_weight * kl;
    l.terms = {{"l1", l1}, {"kl", kl}};
    l.samples = x_.size(0);
    l1s_.push_back(l1.item<double>());
    return l;
  }

  // After training: the scaling factor, as SD's 0.18215 was found (unit variance of the scaled
  // latents), from the same image stream.
  double scaling_factor() {
    torch::NoGradGuard ng;
    std::vector<torch::Tensor> means;
    for (int64_t n = 0; n < o_.scale_samples; n += o_.batch_size)
      means.push_back(
          vae_->encode(
                  read_batch(*reader_, pool_, rng_, std::min(o_.batch_size, o_.scale_samples - n), size_).to(device_))
              .mean);
    return 1.0 / torch::cat(means).std().item<double>();
  }
  VaeRole& vae() { return *vae_; }
  const std::vector<double>& l1s() const { return l1s_; }

 private:
  const ExperimentConfig& cfg_;
  const VaePretrainOptions& o_;
  std::shared_ptr<CrossViewDataset> data_;
  const int64_t size_;
  Rng rng_;
  at::Generator gen_;
  c10::Device device_{c10::kCPU};
  std::vector<ImageSource> pool_;
  std::unique_ptr<SampleReader> reader_;
  std::shared_ptr<VaeRole> vae_;
  torch::Tensor x_;
  std::vector<double> l1s_;
};

}  // namespace

VaePretrainResult pretrain_vae(const ExperimentConfig& cfg, const VaePretrainOptions& o, const std::string& out_dir) {
  const auto t0 = SteadyClock::now();
  VaePretrainResult res;
  res.weights = (fs::path(out_dir) / "vae.safetensors").string();
  const std::string info = (fs::path(out_dir) / "vae.json").string();
  BuildContext ctx;
  auto data = build_component<DatasetFamily>(cfg.data, ctx);
  const int64_t size = data->options().transform.satellite.size;
  const nlohmann::json settings = {{"steps", o.steps},         {"batch_size", o.batch_size}, {"lr", o.lr},
                                   {"kl_weight", o.kl_weight}, {"seed", cfg.run.seed},       {"size", size}};
  if (const nlohmann::json j = finished_stand_in(res.weights, info, settings); !j.is_null()) {
    res.scaling_factor = j.at("scaling_factor").get<double>();
    res.l1_first = j.value("l1_first", 0.0);
    res.l1_last = j.value("l1_last", 0.0);
    res.reused = true;
    return res;
  }
  if (o.steps < 1 || o.batch_size < 1) throw Error("vae pre-training: steps and batch_size must be >= 1");
  fs::create_directories(out_dir);

  VaeTask task(cfg, o, data);
  run_stand_in(task,
               stand_in_loop(o.steps, o.lr, cfg.run.device, (fs::path(out_dir) / "vae-training").string(), settings));
  std::tie(res.l1_first, res.l1_last) = curve_ends(task.l1s());
  res.scaling_factor = task.scaling_factor();
  for (auto& p : task.vae().parameters()) p.set_requires_grad(false);

  save_module(task.vae(), res.weights, "dul vae pre-training");
  res.seconds = seconds_since(t0);
  const nlohmann::json j = {{"scaling_factor", res.scaling_factor},
                            {"l1_first", res.l1_first},
                            {"l1_last", res.l1_last},
                            {"settings", settings},
                            {"seconds", res.seconds}};
  write_file_atomic(info, j.dump(2) + "\n");  // written last: its presence marks a finished file
  spdlog::info("vae pre-training: {} steps in {:.0f} s, L1 {:.4f} -> {:.4f}, scaling factor {:.4f}", o.steps,
               res.seconds, res.l1_first, res.l1_last, res.scaling_factor);
  return res;
}

}  // namespace dul
