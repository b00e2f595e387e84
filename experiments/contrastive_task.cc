#include "experiments/contrastive_task.h"

#include <torch/torch.h>

#include <filesystem>
#include <map>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/safetensors.h"
#include "core/io/tensor_io.h"
#include "core/registry/build_context.h"
#include "core/runtime/log.h"
#include "core/runtime/rng.h"
#include "core/runtime/runtime.h"
#include "core/train/distributed.h"
#include "datasets/batch_loader.h"
#include "datasets/data_check.h"
#include "datasets/sample_reader.h"
#include "experiments/inference.h"
#include "modules/weights.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

namespace F = torch::nn::functional;

// The pooled, normalised feature: one descriptor per image.
torch::Tensor embed(PromptEncoderRole& enc, const torch::Tensor& x) {
  return F::normalize(enc.forward(x).spatial.mean({2, 3}), F::NormalizeFuncOptions().dim(1));
}

// Cross-entropy of each row of `logits` against `target` rows (distributions).
torch::Tensor soft_cross_entropy(const torch::Tensor& logits, const torch::Tensor& target) {
  return -(target * torch::log_softmax(logits, 1)).sum(1).mean();
}

class ContrastiveTask final : public TrainTask {
 public:
  explicit ContrastiveTask(const ExperimentConfig& cfg) : cfg_(cfg), seed_(static_cast<uint64_t>(cfg.run.seed)) {}

  std::string name() const override { return "contrastive baseline"; }

  void setup(const TaskContext& ctx) override {
    device_ = ctx.device;
    torch::manual_seed(seed_);
    if (!cfg_.data.enabled()) throw ConfigError("train: the config has no `data:` section");
    BuildContext dctx;
    data_ = build_component<DatasetFamily>(cfg_.data, dctx);
    if (data_->train_pairs().empty()) throw Error("train: the dataset has no training pairs");
    check_training_files(*data_, 0);
    reader_ = std::make_unique<SampleReader>(data_->options().transform, data_->options().on_bad_sample,
                                             &data_->bad_samples(), false);
    loader_ = std::make_unique<BatchLoader<TrainBatch>>(
        data_->train_pairs().size(), cfg_.train.loader, seed_,
        [this](const std::vector<size_t>& idx, int64_t epoch) {
          return read_train_batch(*data_, *reader_, idx, seed_, epoch);
        },
        ctx.dist->rank(), ctx.dist->world());
    DiffusionUavLoc model = build_model(cfg_, device_);
    enc_ = model->prompt_encoder;
    if (!enc_)
      throw ConfigError("task: contrastive needs the model's prompt encoder (model.prompt_encoder), which it trains");
    for (auto& p : enc_->parameters()) p.set_requires_grad(true);
    enc_->frozen = false;
    enc_->train(true);
    logit_scale_ = torch::full({}, std::log(1.0 / cfg_.contrastive.temperature), torch::TensorOptions().device(device_))
                       .requires_grad_(true);
    spdlog::info(
        "contrastive baseline: shared {} on UAV and satellite images, {} pairs, label smoothing {}, temperature {} "
        "(learned)",
        cfg_.model.prompt_encoder.type, data_->train_pairs().size(), cfg_.contrastive.label_smoothing,
        cfg_.contrastive.temperature);
  }

  ParamGroups param_groups() override {
    return {{"encoder", enc_->parameters(), 1.0, true}, {"logit_scale", {logit_scale_}, 1.0, false}};
  }
  NamedTensors checkpoint_tensors() const override {
    NamedTensors out;
    for (const auto& [n, t] : state_dict(*enc_, true)) out.emplace_back("model.prompt_encoder." + n, t);
    out.emplace_back("logit_scale", logit_scale_);
    return out;
  }
  int64_t batches_per_epoch() const override { return loader_->batches_per_epoch(); }
  void start_epoch(int64_t epoch, int64_t batch_in_epoch) override { loader_->start_epoch(epoch, batch_in_epoch); }
  int64_t fetch(int64_t n) override {
    micro_.clear();
    while (static_cast<int64_t>(micro_.size()) < n) {
      auto b = loader_->next();
      if (!b) break;
      micro_.push_back(std::move(*b));
    }
    return static_cast<int64_t>(micro_.size());
  }

  MicroLoss forward(int64_t m, int64_t, bool) override {
    MicroLoss l;
    const TrainBatch& b = micro_[static_cast<size_t>(m)];
    if (b.drone.size() == 0) return l;
    const torch::Tensor fd = embed(*enc_, b.drone.image.to(device_));
    const torch::Tensor fs = embed(*enc_, b.satellite.image.to(device_));
    const torch::Tensor logits = logit_scale_.clamp_max(std::log(100.0)).exp() * torch::mm(fd, fs.t());
    // Two pairs of one place in a batch are both positives (Sample4Geo samples them apart).
    const torch::Tensor lab = b.drone.label.to(device_);
    const torch::Tensor same = lab.unsqueeze(1).eq(lab.unsqueeze(0)).to(torch::kFloat);
    const double eps = cfg_.contrastive.label_smoothing;
    const auto n = static_cast<double>(b.drone.size());
    const torch::Tensor target = (1 - eps) * same / same.sum(1, true) + eps / n;
    const torch::Tensor loss = 0.5 * (soft_cross_entropy(logits, target) + soft_cross_entropy(logits.t(), target));
    const torch::Tensor hit = logits.argmax(1).eq(torch::arange(b.drone.size(), lab.options())) |
                              same.gather(1, logits.argmax(1, true)).squeeze(1).gt(0);
    l.total = loss;
    l.terms = {{"infonce", loss}};
    l.logs = {{"temperature", 1.0 / logit_scale_.exp().item<double>()},
              {"batch_top1", hit.to(torch::kFloat).mean().item<double>()}};
    l.samples = b.drone.size();
    return l;
  }
  void finish(bool) override {
    enc_->train(false);
    data_->bad_samples().report("train");
  }

 private:
  const ExperimentConfig& cfg_;
  uint64_t seed_;
  c10::Device device_{c10::kCPU};
  std::shared_ptr<CrossViewDataset> data_;
  std::unique_ptr<SampleReader> reader_;
  std::unique_ptr<BatchLoader<TrainBatch>> loader_;
  std::vector<TrainBatch> micro_;
  std::shared_ptr<PromptEncoderRole> enc_;
  torch::Tensor logit_scale_;
};

class ContrastiveDescriber : public Describer {
 public:
  ContrastiveDescriber(DiffusionUavLoc model, c10::Device device) : model_(std::move(model)), device_(device) {
    model_->prompt_encoder->train(false);
  }
  torch::Tensor drone(const DroneBatch& b) override { return embed(*model_->prompt_encoder, b.image.to(device_)); }
  torch::Tensor satellite(const SatelliteBatch& b) override {
    return embed(*model_->prompt_encoder, b.image.to(device_));
  }

 private:
  DiffusionUavLoc model_;
  c10::Device device_;
};

}  // namespace

std::unique_ptr<TrainTask> make_contrastive_task(const ExperimentConfig& cfg) {
  return std::make_unique<ContrastiveTask>(cfg);
}

std::unique_ptr<Describer> load_contrastive_describer(const ExperimentConfig& cfg, const std::string& run_dir) {
  const c10::Device device = resolve_device(cfg.run.device);
  DiffusionUavLoc model = build_model(cfg, device);
  if (!model->prompt_encoder) throw ConfigError("task: contrastive needs the model's prompt encoder");
  const std::string file = (fs::path(resolve_checkpoint(run_dir)) / "model.safetensors").string();
  std::map<std::string, torch::Tensor> mine;
  for (auto& [n, t] : state_dict(*model->prompt_encoder, true)) mine["model.prompt_encoder." + n] = t;
  const SafetensorsFile f = SafetensorsFile::open(file);
  torch::NoGradGuard ng;
  size_t loaded = 0;
  for (const auto& info : f.tensors()) {
    auto it = mine.find(info.name);
    if (it == mine.end()) continue;  // the logit scale
    const torch::Tensor t = read_tensor(f, info);
    if (t.sizes() != it->second.sizes())
      throw FormatError(file + ": '" + info.name + "' has shape " + shape_string(t.sizes()));
    it->second.copy_(t);
    ++loaded;
  }
  if (loaded != mine.size())
    throw FormatError(fmt::format("{}: {} of the encoder's {} tensors (not a contrastive baseline's checkpoint?)", file,
                                  loaded, mine.size()));
  return std::make_unique<ContrastiveDescriber>(model, device);
}

}  // namespace dul
