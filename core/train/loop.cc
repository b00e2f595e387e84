#include "core/train/loop.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <set>

#include <fmt/format.h>

#include "core/error.h"
#include "core/optim/optimizer_state.h"
#include "core/optim/scheduler.h"
#include "core/registry/build_context.h"
#include "core/runtime/log.h"
#include "core/runtime/runtime.h"
#include "core/runtime/stopwatch.h"
#include "core/runtime/torch_compat.h"
#include "core/train/checkpoint.h"
#include "core/train/distributed.h"
#include "core/train/ema.h"
#include "core/train/grad_scaler.h"
#include "core/train/signals.h"

namespace dul {
namespace {

// CUDA autocast for the forward pass, off again when the pass ends.
class Autocast {
 public:
  Autocast(bool on, c10::ScalarType dtype) : on_(on) {
    if (on_) compat::set_cuda_autocast(true, dtype);
  }
  ~Autocast() {
    if (on_) compat::set_cuda_autocast(false, c10::ScalarType::Float);
  }

 private:
  bool on_;
};

class Loop final : public TrainerHost {
 public:
  Loop(TrainTask& task, const LoopSetup& s) : task_(task), s_(s), o_(s.options), name_(task.name()) {}
  TrainResult run();

  // TrainerHost
  TrainTask& task() override { return task_; }
  const std::string& task_name() const override { return name_; }
  const TrainState& state() const override { return state_; }
  const std::string& run_dir() const override { return folder_.dir; }
  bool is_main() const override { return dist_->is_main(); }
  int64_t steps_per_epoch() const override { return task_.batches_per_epoch() / o_.accumulate; }
  int64_t total_steps() const override { return total_steps_; }
  torch::optim::Optimizer& optimizer() override { return *optim_; }
  LrSchedule& schedule() override { return *sched_; }
  std::string save_checkpoint(const std::string& name, bool every_rank) override;
  const std::map<std::string, cv::Mat>& images() const override { return task_.images(); }
  void set_metrics(const std::map<std::string, double>& m) override { state_.metrics = m; }
  bool want_images() const override { return want_images_; }
  void request_images() override { want_images_ = true; }

 private:
  void setup();
  void resume();
  StepStats step();
  std::vector<torch::Tensor> trainable() const;
  NamedTensors checkpoint_tensors() const;
  void each_hook(const std::function<void(Hook&)>& f) {
    for (auto& h : hooks_) f(*h);
  }

  TrainTask& task_;
  const LoopSetup& s_;
  const LoopOptions& o_;
  std::string name_;
  RunFolder folder_;
  c10::Device device_{c10::kCPU};
  std::unique_ptr<Distributed> dist_;
  std::shared_ptr<torch::optim::Optimizer> optim_;
  std::shared_ptr<LrSchedule> sched_;
  std::vector<std::shared_ptr<Hook>> hooks_;
  std::unique_ptr<GradScaler> scaler_;
  std::unique_ptr<WeightAverage> ema_;  // checkpointed as ema.<name>
  TrainState state_;
  int64_t total_steps_ = 0;
  bool want_images_ = false;
};

void Loop::setup() {
  dist_ = std::make_unique<Distributed>(DistEnv::from_environment(), o_.backend, o_.dist_timeout_s);
  device_ = resolve_device(s_.device);
  if (s_.threads > 0 && !std::getenv("DUL_THREADS")) configure_threads(s_.threads);  // --nproc ranks share the cores
  if (device_.is_cuda() && dist_->active())
    device_ = c10::Device(c10::kCUDA, static_cast<c10::DeviceIndex>(DistEnv::from_environment().local_rank));
  folder_ = open_run_folder(s_.folder, *dist_, device_);
  task_.setup(TaskContext{device_, dist_.get(), folder_.dir});

  ParamGroups groups = task_.param_groups();
  // Identical starting weights on every rank, whatever each rank's initialisation did.
  std::vector<torch::Tensor> all_trainable;
  for (auto& g : groups)
    for (auto& p : g.params) all_trainable.push_back(p);
  {
    torch::NoGradGuard ng;
    dist_->broadcast(all_trainable);
  }
  BuildContext octx;
  octx.provide(TrainableGroups{groups});
  // A batch larger than the training set (batches drop the last partial one) trains nothing:
  // an error, not a run of 0 steps that exits 0.
  if (task_.batches_per_epoch() < o_.accumulate)
    throw ConfigError(
        fmt::format("{}: {} loader batches per epoch, fewer than train.accumulate ({}): the batch size is "
                    "larger than the training set allows",
                    name_, task_.batches_per_epoch(), o_.accumulate));
  const int64_t per_epoch = task_.batches_per_epoch() / o_.accumulate;
  total_steps_ = o_.max_steps > 0 ? std::min(o_.max_steps, per_epoch * o_.epochs) : per_epoch * o_.epochs;
  octx.provide(TrainingLength{total_steps_});
  optim_ = build_component<OptimizerFamily>(s_.optimizer, octx);
  sched_ = build_component<SchedulerFamily>(s_.scheduler, octx);
  sched_->attach(*optim_);
  scaler_ = std::make_unique<GradScaler>(device_.is_cuda() && o_.precision == Precision::Fp16);
  if (o_.ema.enabled()) ema_ = std::make_unique<WeightAverage>(task_.averaged_weights(), o_.ema);
  if (o_.precision != Precision::Fp32 && !device_.is_cuda())
    spdlog::warn("train.precision {} needs CUDA; training in fp32 on {}",
                 o_.precision == Precision::Fp16 ? "fp16" : "bf16", device_.str());
  for (const auto& spec : s_.hooks.items) {
    BuildContext hctx;
    hooks_.push_back(build_component<HookFamily>(spec, hctx));
  }
  std::stable_sort(hooks_.begin(), hooks_.end(), [](const auto& a, const auto& b) { return a->order() < b->order(); });
  if (is_main())
    spdlog::info("{}: run folder {}; {} steps per epoch, {} steps in all, {} ({})", name_, folder_.dir, per_epoch,
                 total_steps_, device_.str(), runtime_summary());
}

void Loop::resume() {
  const std::string& from = folder_.resume_from;
  if (from.empty()) return;
  const CheckpointContents c = read_checkpoint(from);
  std::map<std::string, torch::Tensor> by_name;
  for (const auto& [n, t] : checkpoint_tensors()) by_name[n] = t;
  torch::NoGradGuard ng;
  bool had_average = false;
  for (const auto& [n, t] : c.model) {
    const bool is_average = n.rfind(kEmaPrefix, 0) == 0;
    had_average = had_average || is_average;
    if (is_average && !ema_) continue;  // train.ema was turned off: the run goes on without it
    auto it = by_name.find(n);
    if (it == by_name.end()) throw FormatError(from + "/model.safetensors: '" + n + "' is not a tensor of this model");
    if (it->second.sizes() != t.sizes())
      throw FormatError(from + "/model.safetensors: '" + n + "' has shape " + shape_string(t.sizes()) + ", the model " +
                        shape_string(it->second.sizes()));
    it->second.copy_(t.to(it->second.device(), it->second.scalar_type()));
  }
  // Every tensor that trains must come from the checkpoint: one missing would go on at its fresh
  // initialisation. (Frozen ones come from their pretrained weights; save_all_parameters may differ.)
  {
    std::set<std::string> have;
    for (const auto& [n, t] : c.model) have.insert(n);
    std::set<const void*> trains;
    for (const auto& p : trainable()) trains.insert(p.unsafeGetTensorImpl());
    for (const auto& [n, t] : checkpoint_tensors()) {
      if (n.rfind(kEmaPrefix, 0) == 0 || !trains.count(t.unsafeGetTensorImpl())) continue;
      if (!have.count(n))
        throw FormatError(from + "/model.safetensors: tensor '" + n +
                          "', which this run trains, is missing (a changed "
                          "choice of what trains is a new run, not a resume)");
    }
  }
  if (ema_) {
    if (had_average) {
      ema_->set_updates(c.state.value("ema_updates", int64_t{0}));
    } else {
      // train.ema turned on for a resumed run: the average starts from the resumed weights.
      spdlog::info("resume: {} holds no weight average; train.ema starts from its weights", from);
      ema_->restart_from_weights();
    }
  }
  NamedTensors opt;
  for (const auto& [n, t] : c.optimizer) {
    if (n == "rng.cpu") {
      at::Generator g = torch::globalContext().defaultGenerator(torch::kCPU);
      g.set_state(t);
    } else {
      opt.emplace_back(n, t);
    }
  }
  const int64_t restored = load_optimizer_state(*optim_, opt, from + "/optimizer.safetensors");
  state_ = TrainState::from_json(c.state.at("train"));
  // A state that exists for every parameter after its first step (Adam's moments): none at all
  // means the file was replaced, not that the run restarts its moments in silence.
  if (optimizer_keeps_state_per_step(*optim_) && state_.step > 0 && restored == 0 && !trainable().empty())
    throw FormatError(from +
                      "/optimizer.safetensors: no optimizer state for any parameter, but the checkpoint is at step " +
                      std::to_string(state_.step));
  if (c.state.contains("scaler"))
    scaler_->restore(c.state["scaler"].value("scale", 1.0), c.state["scaler"].value("good", 0));
  task_.restore_state(c.state);
  if (is_main())
    spdlog::info("resumed from {} at step {} (epoch {}, batch {})", from, state_.step, state_.epoch,
                 state_.batch_in_epoch);
}

std::vector<torch::Tensor> Loop::trainable() const {
  std::vector<torch::Tensor> out;
  for (const auto& g : optim_->param_groups())
    for (const auto& p : g.params()) out.push_back(p);
  return out;
}

NamedTensors Loop::checkpoint_tensors() const {
  NamedTensors out = task_.checkpoint_tensors();
  if (ema_)
    for (const auto& s : ema_->named_shadows()) out.push_back(s);
  return out;
}

std::string Loop::save_checkpoint(const std::string& base_name, bool every_rank) {
  if (!is_main() && !every_rank) return folder_.dir + "/checkpoints/" + base_name;
  const std::string name = is_main() ? base_name : base_name + "-rank" + std::to_string(dist_->rank());
  CheckpointContents c;
  c.model = checkpoint_tensors();
  for (const auto& [n, t] : c.model)
    if (!torch::isfinite(t).all().item<bool>())
      throw Error("checkpoint " + name + ": tensor '" + n +
                  "' holds NaN or Inf; not saved (the previous checkpoint is kept)");
  c.optimizer = optimizer_state(*optim_);
  c.optimizer.emplace_back("rng.cpu", torch::globalContext().defaultGenerator(torch::kCPU).get_state());
  c.state = task_.checkpoint_state();
  c.state["train"] = state_.to_json();
  c.state["world_size"] = dist_->world();
  c.state["scaler"] = {{"scale", scaler_->scale()}, {"good", scaler_->good_steps()}};
  if (ema_) c.state["ema_updates"] = ema_->updates();
  return write_checkpoint(folder_.dir + "/checkpoints", name, c);
}

StepStats Loop::step() {
  StepStats st;
  const auto t0 = SteadyClock::now();
  const int64_t micro = o_.accumulate;
  task_.begin_step(state_.step);
  optim_->zero_grad();
  const bool amp = device_.is_cuda() && o_.precision != Precision::Fp32;
  const c10::ScalarType amp_dtype = o_.precision == Precision::Bf16 ? c10::kBFloat16 : c10::kHalf;
  std::map<std::string, double> term_sum;
  double loss_sum = 0;
  bool finite = true;
  for (int64_t m = 0; m < micro; ++m) {
    MicroLoss l;
    {
      Autocast ac(amp, amp_dtype);
      l = task_.forward(m, state_.step, want_images_ && m == 0 && is_main());
    }
    if (l.samples == 0) continue;
    for (const auto& [name, v] : l.terms) {
      if (!torch::isfinite(v).all().item<bool>()) {
        const std::string what = fmt::format("step {}: loss term '{}' is {}", state_.step, name, v.item<double>());
        if (o_.on_nan == NanPolicy::Stop) throw Error(what + " (train.on_nan: stop; the last checkpoint is intact)");
        spdlog::warn("{}; skipping the step (train.on_nan: skip)", what);
        finite = false;
      }
      term_sum[name] += v.item<double>() / static_cast<double>(micro);
    }
    if (!finite) break;
    for (const auto& [k, v] : l.logs) term_sum[k] += v / static_cast<double>(micro);
    loss_sum += l.total.item<double>() / static_cast<double>(micro);
    scaler_->scale_loss(l.total / static_cast<double>(micro)).backward();
    st.samples += l.samples;
  }
  // The collective decision: any rank's non-finite loss skips the step everywhere.
  const auto bad = dist_->all_reduce_sum(torch::tensor({finite ? 0.0f : 1.0f}));
  finite = bad.item<float>() == 0.0f;
  const std::vector<torch::Tensor> params = trainable();
  std::vector<std::pair<std::string, double>> inspected;
  if (finite) {
    dist_->average_gradients(params);
    const bool grads_ok = scaler_->unscale(params);
    scaler_->update(grads_ok);
    if (grads_ok) {
      if (is_main()) task_.inspect_gradients(inspected);
      if (o_.clip_grad_norm > 0) torch::nn::utils::clip_grad_norm_(params, o_.clip_grad_norm);
      optim_->step();
    } else {
      finite = false;  // fp16 overflow: the scaler halves its scale and the step is skipped
    }
  }
  optim_->zero_grad();
  st.skipped = !finite;
  st.loss = loss_sum;
  for (const auto& [k, v] : term_sum) st.terms.emplace_back(k, v);
  st.terms.insert(st.terms.end(), inspected.begin(), inspected.end());
  st.lr = optim_->param_groups().empty() ? 0 : optim_->param_groups()[0].options().get_lr();
  st.compute_s = seconds_since(t0);
  want_images_ = false;
  return st;
}

TrainResult Loop::run() {
  setup();
  resume();
  install_stop_handlers();
  const TrainingStopScope stop_at_steps;  // a signal stops this loop at a step, after a checkpoint
  bool completed = false;
  each_hook([&](Hook& h) { h.before_train(*this); });
  try {
    const int64_t acc = o_.accumulate;
    bool stop = false;
    while (!stop && state_.epoch < o_.epochs && state_.step < total_steps_) {
      task_.start_epoch(state_.epoch, state_.batch_in_epoch);
      each_hook([&](Hook& h) { h.before_epoch(*this); });
      while (state_.step < total_steps_) {
        const auto t_data = SteadyClock::now();
        if (task_.fetch(acc) < acc) break;  // the epoch's tail cannot fill a step
        const double data_s = seconds_since(t_data);
        each_hook([&](Hook& h) { h.before_step(*this); });
        StepStats st = step();
        st.data_s = data_s;
        state_.batch_in_epoch += acc;
        state_.samples +=
            static_cast<int64_t>(dist_->all_reduce_sum(torch::tensor({static_cast<float>(st.samples)})).item<float>());
        if (st.skipped)
          ++state_.skipped_steps;
        else
          ++state_.step;
        if (ema_ && !st.skipped) ema_->update(state_.step);  // before the hooks: a checkpoint holds this step's average
        each_hook([&](Hook& h) { h.after_step(*this, st); });
        const float want_stop = dist_->all_reduce_sum(torch::tensor({stop_requested() ? 1.0f : 0.0f})).item<float>();
        if (want_stop > 0) {
          stop = true;
          break;
        }
      }
      if (stop) break;
      ++state_.epoch;
      state_.batch_in_epoch = 0;
      each_hook([&](Hook& h) { h.after_epoch(*this); });
    }
    completed = !stop;
  } catch (...) {
    for (auto& h : hooks_) {
      try {
        h->after_train(*this, false);
      } catch (const std::exception& e) {
        spdlog::error("hook teardown failed: {}", e.what());
      }
    }
    throw;
  }
  each_hook([&](Hook& h) { h.after_train(*this, completed); });
  task_.finish(completed);
  TrainResult r{folder_.dir, state_, completed, stop_signal()};
  if (!completed && is_main())
    spdlog::info("{}: stopped by signal {} after step {}; checkpoint written; resume with --resume auto", name_,
                 r.signal, state_.step);
  return r;
}

}  // namespace

TrainResult run_loop(TrainTask& task, const LoopSetup& setup) {
  Loop loop(task, setup);
  return loop.run();
}

}  // namespace dul
