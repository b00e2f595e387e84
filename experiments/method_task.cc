#include "experiments/method_task.h"
#include "core/registry/build_context.h"
#include "datasets/text_prompts.h"

#include <torch/torch.h>

#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/runtime/log.h"
#include "core/runtime/rng.h"
#include "core/runtime/stopwatch.h"
#include "core/train/distributed.h"
#include "datasets/batch_loader.h"
#include "datasets/cross_view_dataset.h"
#include "datasets/data_check.h"
#include "datasets/prompt_registration.h"
#include "datasets/sample_reader.h"
#include "datasets/transforms.h"
#include "experiments/grad_norms.h"
#include "experiments/inference.h"
#include "experiments/loss_inputs.h"
#include "experiments/model_task.h"
#include "losses/loss.h"
#include "modules/model.h"
#include "modules/weights.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

struct Term {
  std::string name;
  std::shared_ptr<Loss> loss;
};

class MethodTask final : public TrainTask, public ModelTask {
 public:
  explicit MethodTask(const ExperimentConfig& cfg) : cfg_(cfg), seed_(static_cast<uint64_t>(cfg.run.seed)) {}

  std::string name() const override { return "train"; }
  void setup(const TaskContext& ctx) override;
  ParamGroups param_groups() override;
  NamedTensors checkpoint_tensors() const override;
  NamedTensors averaged_weights() const override;
  nlohmann::json checkpoint_state() const override {
    return {{"seed", cfg_.run.seed}, {"model_tensors", cfg_.train.save_all_parameters ? "all" : "trainable"}};
  }
  int64_t batches_per_epoch() const override { return loader_->batches_per_epoch(); }
  void start_epoch(int64_t epoch, int64_t batch_in_epoch) override { loader_->start_epoch(epoch, batch_in_epoch); }
  int64_t fetch(int64_t n) override;
  // Every step's randomness from (seed, step), each sample's t and noise from (seed, step, its
  // index): a resumed run, and a run on more ranks, draw the same values.
  void begin_step(int64_t step) override {
    torch::manual_seed(derive_seed(seed_, 0x5eed, static_cast<uint64_t>(step)));
  }
  MicroLoss forward(int64_t m, int64_t step, bool keep_images) override;
  void inspect_gradients(std::vector<std::pair<std::string, double>>& log) override {
    if (!cfg_.train.log_grad_norms) return;
    for (const auto& [group, norm] : gradient_norms(*model_)) log.emplace_back("grad/" + group, norm);
  }
  const std::map<std::string, cv::Mat>& images() const override { return images_; }
  void finish(bool) override { data_->bad_samples().report("train"); }

  // ModelTask
  DiffusionUavLoc& model() override { return model_; }
  CrossViewDataset& dataset() override { return *data_; }

 private:
  void build_data(int rank, int world);
  void build_losses();
  std::vector<torch::Tensor> loss_parameters() const;  // the trainable ones of the terms and the combiner
  void log_summary() const;
  void keep_images(const TrainBatch& b, const TrainOutputs& o);

  const ExperimentConfig& cfg_;
  const uint64_t seed_;
  c10::Device device_{c10::kCPU};
  bool main_ = true;
  std::shared_ptr<CrossViewDataset> data_;
  std::unique_ptr<SampleReader> reader_;
  std::shared_ptr<const std::map<std::string, double>> sat_turns_;  // satellite_to_prompt_turns
  std::unique_ptr<BatchLoader<TrainBatch>> loader_;
  std::vector<TrainBatch> micro_;  // the fetched step
  DiffusionUavLoc model_{nullptr};
  std::vector<Term> terms_;
  std::shared_ptr<Loss> combiner_;
  std::map<std::string, cv::Mat> images_;
};

void MethodTask::setup(const TaskContext& ctx) {
  device_ = ctx.device;
  main_ = ctx.dist->is_main();
  torch::manual_seed(seed_);
  build_data(ctx.dist->rank(), ctx.dist->world());
  if (sat_turns_ && main_ && !ctx.run_dir.empty()) {
    // For the record (and docs/stage1.md's check against a synthetic world's truth).
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [prompt, deg] : *sat_turns_) j[prompt] = deg;
    write_file_atomic((fs::path(ctx.run_dir) / "satellite_turns.json").string(), j.dump(1) + "\n");
  }
  model_ = build_model(cfg_, device_);
  // Continuous random changes of the prompt make every training prompt new: no cache then.
  const auto& tr = data_->options().transform;
  auto varies = [](const ViewTransformOptions& v) {
    return v.crop_pad > 0 || v.jitter.brightness > 0 || v.jitter.contrast > 0 || v.jitter.saturation > 0;
  };
  if (model_->prompt_cache() && (varies(tr.prompt) || (tr.prompt_follows_satellite && tr.satellite.crop_pad > 0))) {
    model_->disable_prompt_cache();
    if (main_) spdlog::info("model.prompt_cache_mb: off, data.transform.prompt jitters or crops the prompts at random");
  }
  build_losses();
  log_summary();
}

void MethodTask::build_data(int rank, int world) {
  if (!cfg_.data.enabled()) throw ConfigError("train: the config has no `data:` section");
  BuildContext dctx;
  data_ = build_component<DatasetFamily>(cfg_.data, dctx);
  if (data_->train_pairs().empty()) throw Error("train: the dataset has no training pairs");
  // Before step 1, not mid-way through a long run: one bad file among thousands stops here.
  check_training_files(*data_, 0);
  reader_ = std::make_unique<SampleReader>(data_->options().transform, data_->options().on_bad_sample,
                                           &data_->bad_samples(), true, data_->text_prompts());
  if (const int turns = data_->options().transform.satellite_to_prompt_turns; turns > 1) {
    // Prompts in a reconstruction's own frame: each satellite target turned into its prompt's.
    const auto t0 = SteadyClock::now();
    sat_turns_ = std::make_shared<const std::map<std::string, double>>(
        register_satellites_to_prompts(data_->train_drone(), data_->train_satellite(), turns, cfg_.run.threads));
    reader_->set_satellite_turns(sat_turns_);
    spdlog::info("train: satellites registered to their prompts' frames (best of {} turns) in {:.1f} s", turns,
                 seconds_since(t0));
  }
  loader_ = std::make_unique<BatchLoader<TrainBatch>>(
      data_->train_pairs().size(), cfg_.train.loader, seed_,
      [this](const std::vector<size_t>& idx, int64_t epoch) {
        return read_train_batch(*data_, *reader_, idx, seed_, epoch);
      },
      rank, world);
}

void MethodTask::build_losses() {
  std::vector<std::string> term_names;
  for (const auto& [name, spec] : cfg_.losses.items) {
    if (!spec.enabled()) continue;
    BuildContext lctx;
    auto l = build_component<LossFamily>(spec, lctx);
    l->to(device_);
    if (l->is_combiner()) {
      if (combiner_) throw ConfigError("losses: more than one combiner (" + name + ")");
      combiner_ = l;
    } else {
      terms_.push_back({name, l});
      term_names.push_back(name);
    }
  }
  if (terms_.empty()) throw ConfigError("losses: no loss term is enabled");
  if (combiner_) combiner_->declare_terms(term_names);
}

std::vector<torch::Tensor> MethodTask::loss_parameters() const {
  std::vector<torch::Tensor> out;
  for (const auto& t : terms_)
    for (auto& p : t.loss->parameters())
      if (p.requires_grad()) out.push_back(p);
  if (combiner_)
    for (auto& p : combiner_->parameters())
      if (p.requires_grad()) out.push_back(p);
  return out;
}

// One group per trainable component, one for the losses' own parameters.
ParamGroups MethodTask::param_groups() {
  ParamGroups groups = model_->param_groups();
  const std::vector<torch::Tensor> loss_params = loss_parameters();
  if (!loss_params.empty()) groups.push_back({"losses", loss_params, 1.0, false});
  return groups;
}

void MethodTask::log_summary() const {
  if (!main_) return;
  spdlog::info("{} training pairs", data_->train_pairs().size());
  spdlog::info("{:<16} {:>14} {:>14}", "component", "parameters", "trainable");
  int64_t total = 0, train = 0;
  for (const auto& [name, n, t] : model_->parameter_report()) {
    spdlog::info("{:<16} {:>14} {:>14}", name, n, t);
    total += n;
    train += t;
  }
  int64_t lp = 0;
  for (const auto& p : loss_parameters()) lp += p.numel();
  if (lp) spdlog::info("{:<16} {:>14} {:>14}", "losses", lp, lp);
  spdlog::info("{:<16} {:>14} {:>14}", "total", total + lp, train + lp);
  std::string names;
  for (const auto& t : terms_)
    names += (names.empty() ? "" : ", ") + t.name +
             (combiner_ && combiner_->weighs(t.name) ? " (uncertainty)" : fmt::format(" (x {})", t.loss->weight));
  spdlog::info("loss terms: {}", names);
}

NamedTensors MethodTask::checkpoint_tensors() const {
  NamedTensors out;
  const bool all = cfg_.train.save_all_parameters;
  for (const auto& [n, t] : state_dict(*model_, all))
    if (all || t.requires_grad()) out.emplace_back("model." + n, t);
  for (const auto& term : terms_)
    for (const auto& p : term.loss->named_parameters())
      if (p.value().requires_grad()) out.emplace_back("losses." + term.name + "." + p.key(), p.value());
  if (combiner_)
    for (const auto& p : combiner_->named_parameters())
      if (p.value().requires_grad()) out.emplace_back("losses.combiner." + p.key(), p.value());
  return out;
}

NamedTensors MethodTask::averaged_weights() const {
  NamedTensors w;
  for (const auto& [n, t] : state_dict(*model_, false))
    if (t.requires_grad()) w.emplace_back("model." + n, t);
  return w;
}

int64_t MethodTask::fetch(int64_t n) {
  micro_.clear();
  while (static_cast<int64_t>(micro_.size()) < n) {
    auto b = loader_->next();
    if (!b) break;
    micro_.push_back(std::move(*b));
  }
  return static_cast<int64_t>(micro_.size());
}

MicroLoss MethodTask::forward(int64_t m, int64_t step, bool keep) {
  MicroLoss l;
  TrainBatch& b = micro_[static_cast<size_t>(m)];
  if (b.drone.size() == 0) return l;
  auto to = [&](const torch::Tensor& x) { return x.defined() ? x.to(device_) : x; };
  std::vector<uint64_t> seeds;
  for (size_t i : b.indices) seeds.push_back(derive_seed(seed_, 0x71e5 + static_cast<uint64_t>(step), i));
  const TrainOutputs out = model_->forward_train(to(b.drone.image), to(b.drone.prompt), to(b.drone.priors),
                                                 to(b.drone.prior_mask), to(b.satellite.image), seeds);
  const LossInputs in = make_loss_inputs(out, b, device_);
  for (auto& term : terms_) l.terms.emplace_back(term.name, term.loss->forward(in, l.logs));
  // The combiner's terms go through it; every other term adds weight x value.
  std::vector<std::pair<std::string, torch::Tensor>> combined;
  l.total = torch::zeros({}, l.terms.front().second.options());
  for (size_t k = 0; k < l.terms.size(); ++k) {
    if (combiner_ && combiner_->weighs(l.terms[k].first))
      combined.push_back(l.terms[k]);
    else
      l.total = l.total + l.terms[k].second * terms_[k].loss->weight;
  }
  if (!combined.empty()) l.total = l.total + combiner_->combine(combined, l.logs);
  l.samples = b.drone.size();
  if (keep) keep_images(b, out);
  return l;
}

void MethodTask::keep_images(const TrainBatch& b, const TrainOutputs& o) {
  images_.clear();
  const auto& t = data_->options().transform;
  images_["uav"] = tensor_to_image(b.drone.image[0], t.drone);
  if (b.drone.prompt.defined()) images_["prompt"] = tensor_to_image(b.drone.prompt[0], t.prompt);
  images_["target"] = tensor_to_image(b.satellite.image[0], t.satellite);
  if (o.pred_image.defined()) images_["prediction"] = tensor_to_image(o.pred_image[0].detach(), t.satellite);
}

}  // namespace

std::unique_ptr<TrainTask> make_method_task(const ExperimentConfig& cfg) { return std::make_unique<MethodTask>(cfg); }

}  // namespace dul
