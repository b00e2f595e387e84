// A plugin of every family, and a command, added from this file alone as a new maintainer adds
// them (docs/architecture.md, "Adding a plugin"): no list in the tree names them. Each is
// listed by its family's catalog, configured from YAML (its own keys, with a wrong key named),
// built through its registry and used where the pipeline uses it. The optimizer, schedule,
// hook, loss, dataset and module train together in one run that is stopped and resumed, so
// their state goes through a checkpoint: the resumed run ends bitwise where the uninterrupted
// one does.
#include <gtest/gtest.h>

#include <signal.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <torch/arg.h>
#include <torch/torch.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "apps/cli_main.h"
#include "apps/command.h"
#include "core/config/component.h"
#include "core/config/yaml_io.h"
#include "core/formats/npy.h"
#include "core/io/image_io.h"
#include "core/io/tensor_io.h"
#include "core/optim/optimizer.h"
#include "core/optim/optimizer_state.h"
#include "core/optim/scheduler.h"
#include "core/registry/build_context.h"
#include "core/registry/registry.h"
#include "core/runtime/torch_compat.h"
#include "core/train/checkpoint.h"
#include "core/train/hook.h"
#include "core/train/signals.h"
#include "datasets/cross_view_dataset.h"
#include "experiments/trainer.h"
#include "geometry/renderer.h"
#include "losses/loss.h"
#include "losses/loss_options.h"
#include "modules/component_options.h"
#include "modules/module_family.h"
#include "modules/provisions.h"
#include "modules/roles.h"
#include "priors/prior_source.h"
#include "retrieval/dataset_eval.h"
#include "retrieval/evaluator.h"
#include "retrieval/metric_family.h"
#include "retrieval/metrics.h"
#include "tests/experiments/train_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

// ---- optimizer: signum (the sign of a momentum), with its own state and the codec for it ----
struct SignumOptions {
  double lr = 1e-3;
  double beta = 0.9;
  double weight_decay = 0;
  template <class V>
  void visit(V& v) {
    v("lr", lr, "step size");
    v("beta", beta, "momentum decay");
    v("weight_decay", weight_decay, "decoupled weight decay (per step: w -= lr * weight_decay * w)");
  }
  void validate() const { require(beta >= 0 && beta < 1, "beta", "must be in [0, 1), got {}", beta); }
};
struct SignumGroupOptions : torch::optim::OptimizerCloneableOptions<SignumGroupOptions> {
  explicit SignumGroupOptions(double lr = 1e-3) : lr_(lr) {}
  TORCH_ARG(double, lr);
  TORCH_ARG(double, beta) = 0.9;
  TORCH_ARG(double, weight_decay) = 0;
  double get_lr() const override { return lr(); }
  void set_lr(const double v) override { lr(v); }
};
struct SignumState : torch::optim::OptimizerCloneableParamState<SignumState> {
  TORCH_ARG(torch::Tensor, momentum);
};
class Signum final : public torch::optim::Optimizer {
 public:
  Signum(std::vector<torch::optim::OptimizerParamGroup> groups, const SignumGroupOptions& defaults)
      : Optimizer(std::move(groups), std::make_unique<SignumGroupOptions>(defaults)) {}
  torch::Tensor step(LossClosure) override {
    torch::NoGradGuard ng;
    using Map = std::decay_t<decltype(state_)>;
    for (auto& g : param_groups_) {
      const auto& o = static_cast<const SignumGroupOptions&>(g.options());
      for (auto& p : g.params()) {
        if (!p.grad().defined()) continue;
        auto& slot = state_[compat::optimizer_state_key<Map>(p)];
        if (!slot) {
          auto s = std::make_unique<SignumState>();
          s->momentum(torch::zeros_like(p));
          slot = std::move(s);
        }
        torch::Tensor m = static_cast<SignumState&>(*slot).momentum();
        m.mul_(o.beta()).add_(p.grad(), 1 - o.beta());
        if (o.weight_decay() > 0) p.mul_(1 - o.lr() * o.weight_decay());
        p.add_(m.sign(), -o.lr());
      }
    }
    return {};
  }
};
const Registration<OptimizerFamily, SignumOptions> kSignum(
    "test_signum", "test: the sign of a momentum", [](const SignumOptions& o, BuildContext& ctx) {
      std::vector<torch::optim::OptimizerParamGroup> groups;
      for (const auto& g : ctx.need<TrainableGroups>().groups) {
        auto opts = std::make_unique<SignumGroupOptions>(o.lr * g.lr_scale);
        opts->beta(o.beta).weight_decay(g.weight_decay ? o.weight_decay : 0.0);
        groups.emplace_back(g.params, std::move(opts));
      }
      SignumGroupOptions defaults(o.lr);
      defaults.beta(o.beta);
      return std::make_shared<Signum>(std::move(groups), defaults);
    });
OptimizerStateCodec signum_codec() {
  OptimizerStateCodec c;
  c.save = [](const torch::optim::OptimizerParamState& s, const auto& put) {
    put("momentum", static_cast<const SignumState&>(s).momentum());
  };
  c.load = [](const ParamStateReader& in) -> std::unique_ptr<torch::optim::OptimizerParamState> {
    if (!in.has("momentum")) return nullptr;
    auto s = std::make_unique<SignumState>();
    s->momentum(in.need("momentum"));
    return s;
  };
  c.state_after_first_step = true;
  return c;
}
const OptimizerStateRegistration<Signum> kSignumState("test_signum", signum_codec());

// ---- scheduler: halves the rate every few steps ----
struct HalvingOptions {
  int64_t every = 4;
  template <class V>
  void visit(V& v) {
    v("every", every, "steps per halving");
  }
  void validate() const { require(every >= 1, "every", "must be >= 1, got {}", every); }
};
class Halving final : public LrSchedule {
 public:
  explicit Halving(int64_t every) : every_(every) {}
  double factor(int64_t step) const override { return std::pow(0.5, static_cast<double>(step / every_)); }

 private:
  int64_t every_;
};
const Registration<SchedulerFamily, HalvingOptions> kHalving("test_halving",
                                                             "test: halves the rate every `every` steps",
                                                             [](const HalvingOptions& o, BuildContext&) {
                                                               return std::make_shared<Halving>(o.every);
                                                             });

// ---- hook: SIGTERM after a step, as a scheduler's preemption does ----
struct PreemptOptions {
  int64_t step = 3;
  template <class V>
  void visit(V& v) {
    v("step", step, "raise SIGTERM after this step");
  }
};
class Preempt final : public Hook {
 public:
  explicit Preempt(int64_t s) : s_(s) {}
  void after_step(TrainerHost& h, const StepStats&) override {
    if (h.state().step == s_) ::raise(SIGTERM);
  }

 private:
  int64_t s_;
};
const Registration<HookFamily, PreemptOptions> kPreempt("test_preempt", "test: SIGTERM after a step",
                                                        [](const PreemptOptions& o, BuildContext&) {
                                                          return std::make_shared<Preempt>(o.step);
                                                        });

// ---- loss: L1 between the predicted and the target latent ----
struct L1Latent final : Loss {
  torch::Tensor forward(const LossInputs& in, LogValues&) override {
    return (in.pred_latent - in.target_latent).abs().mean();
  }
};
const Registration<LossFamily, LossCommon> kL1Latent("test_l1_latent", "test: L1 of the latent",
                                                     [](const LossCommon&, BuildContext&) {
                                                       return std::make_shared<L1Latent>();
                                                     });

// ---- dataset: University-1652's layout, the first views of each place only ----
struct FirstViewsOptions : CrossViewOptions {
  int64_t views = 2;
  template <class V>
  void visit(V& v) {
    CrossViewOptions::visit(v);
    v("views", views, "drone views kept per place");
  }
  void validate() const {
    CrossViewOptions::validate();
    require(views >= 1, "views", "must be >= 1, got {}", views);
  }
};
class FirstViews final : public CrossViewDataset {
 public:
  explicit FirstViews(const FirstViewsOptions& o) : CrossViewDataset(o), views_(o.views) {}
  std::string format() const override { return "test_first_views"; }

 protected:
  std::vector<DroneItem> first(std::vector<DroneItem> all) const {
    std::map<std::string, int64_t> seen;
    std::vector<DroneItem> out;
    for (auto& d : all)
      if (seen[d.place]++ < views_) out.push_back(std::move(d));
    return out;
  }
  TrainLists scan_train() override {
    const fs::path root(opts_.root);
    TrainLists t;
    t.drone = first(drone_items((root / "train/drone").string(), 0));
    t.satellite = satellite_items((root / "train/satellite").string());
    return t;
  }
  std::vector<EvalSet> scan_eval() override {
    const fs::path root(opts_.root);
    EvalSet s;
    s.query_drone = first(drone_items((root / "test/query_drone").string(), 0));
    s.gallery_drone = drone_items((root / "test/gallery_drone").string(), 0);
    s.query_satellite = satellite_items((root / "test/query_satellite").string());
    s.gallery_satellite = satellite_items((root / "test/gallery_satellite").string());
    return {s};
  }

 private:
  int64_t views_;
};
const Registration<DatasetFamily, FirstViewsOptions> kFirstViews(
    "test_first_views", "test: University-1652's layout, the first views of each place",
    [](const FirstViewsOptions& o, BuildContext&) { return std::make_shared<FirstViews>(o); });

// ---- module: a latent head of one 1x1 convolution, its dimensions from what others provide ----
struct LinearHeadOptions : ComponentCommon {
  LinearHeadOptions() { trainable = true; }
  template <class V>
  void visit(V& v) {
    ComponentCommon::visit(v);
  }
};
class LinearHead final : public LatentHeadRole {
 public:
  LinearHead(int64_t in, int64_t out, int64_t upscale)
      : conv_(register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 1)))), upscale_(upscale) {}
  torch::Tensor forward(const torch::Tensor& mid) override {
    torch::Tensor z = conv_->forward(mid);
    if (upscale_ == 1) return z;
    return torch::nn::functional::interpolate(z,
                                              torch::nn::functional::InterpolateFuncOptions()
                                                  .scale_factor(std::vector<double>{double(upscale_), double(upscale_)})
                                                  .mode(torch::kNearest));
  }

 private:
  torch::nn::Conv2d conv_;
  int64_t upscale_;
};
const Registration<ModuleFamily, LinearHeadOptions> kLinearHead(
    "test_linear_head", "test: a 1x1 convolution from the mid feature to the latent",
    [](const LinearHeadOptions& o, BuildContext& ctx) {
      const ControlNetShape& cn = ctx.need<ControlNetShape>();
      auto m = std::make_shared<LinearHead>(cn.mid_channels, ctx.need<VaeShape>().latent_channels, cn.downscale);
      set_trainable(*m, o.trainable);
      return m;
    },
    Wiring::needing<ControlNetShape, VaeShape>());

// ---- renderer: the mean colour of the place's images, as a one-colour prompt ----
struct FlatOptions {
  int64_t size = 16;
  template <class V>
  void visit(V& v) {
    v("size", size, "output side in pixels");
  }
  void validate() const { require(size >= 1, "size", "must be >= 1, got {}", size); }
};
class Flat final : public Renderer {
 public:
  explicit Flat(int64_t size) : size_(static_cast<int>(size)) {}
  RenderResult render(const RenderInput& in) override {
    cv::Scalar sum(0, 0, 0);
    for (const auto& path : in.images) sum += cv::mean(read_image(path, cv::IMREAD_COLOR));
    RenderResult r;
    r.image = cv::Mat(size_, size_, CV_8UC3, sum * (1.0 / std::max<size_t>(1, in.images.size())));
    r.sidecar = {{"path", "test_flat"}, {"images", in.images.size()}};
    return r;
  }

 private:
  int size_;
};
const Registration<RendererFamily, FlatOptions> kFlat("test_flat", "test: the mean colour of the images",
                                                      [](const FlatOptions& o, BuildContext&) {
                                                        return std::make_shared<Flat>(o.size);
                                                      });

// ---- prior: an edge map of one value ----
struct ConstantEdgeOptions {
  int64_t value = 255;
  template <class V>
  void visit(V& v) {
    v("value", value, "the map's value, 0 or 255");
  }
  void validate() const { require(value == 0 || value == 255, "value", "must be 0 or 255, got {}", value); }
};
class ConstantEdge final : public PriorSource {
 public:
  explicit ConstantEdge(int value) : value_(value) {}
  std::optional<PriorMap> compute(const PriorInput& in) override {
    return PriorMap{cv::Mat(in.bgr.rows, in.bgr.cols, CV_8U, cv::Scalar(value_)), {}};
  }

 private:
  int value_;
};
const Registration<PriorFamily, ConstantEdgeOptions> kConstantEdge(
    "test_constant_edge", "test: an edge map of one value", [](const ConstantEdgeOptions& o, BuildContext& ctx) {
      prior_kind(ctx, "test_constant_edge", {kPriorEdge});
      return std::make_shared<ConstantEdge>(static_cast<int>(o.value));
    });

// ---- metric: the official protocol's R@1 alone, through the shared reduction ----
class TopOnly final : public RetrievalMetric {
 public:
  RetrievalMetrics compute(const torch::Tensor& q, const std::vector<int64_t>& ql, const torch::Tensor& g,
                           const std::vector<int64_t>& gl) const override {
    const torch::Tensor best = torch::matmul(q, g.t()).argmax(1);
    std::vector<QueryResult> per_query;
    for (int64_t i = 0; i < q.size(0); ++i) {
      const bool hit = gl[static_cast<size_t>(best[i].item<int64_t>())] == ql[static_cast<size_t>(i)];
      per_query.push_back(query_result(hit ? std::vector<int64_t>{0} : std::vector<int64_t>{1}));
    }
    return reduce_results(std::move(per_query), build_label_index(ql, gl, Protocol::official), Protocol::official);
  }
};
const Registration<MetricFamily, NoOptions> kTopOnly("test_top_only", "test: R@1 by the best match alone",
                                                     [](const NoOptions&, BuildContext&) {
                                                       return std::make_shared<TopOnly>();
                                                     });

// ---- a command ----
inline const apps::CommandDeclaration kHelloCommand({"test-hello", "test: prints a greeting", apps::kInspectGroup, ""});
int greeted = 0;
apps::Runner setup_hello(CLI::App& sub) {
  return [] { return ++greeted, 0; };
}
const apps::CommandSetup kHelloSetup("test-hello", setup_hello, apps::Reach::TorchOnly);

// ---- helpers ----
template <class Family>
std::shared_ptr<typename Family::Product> build_from_yaml(const std::string& yaml, BuildContext& ctx) {
  ComponentConfig spec(Family::name, "");
  Field<ComponentConfig>::read(parse_yaml(yaml, "test.yaml"), spec, Family::name);
  return build_component<Family>(spec, ctx);
}

// A UAV image of the tiny world.
std::string some_drone_image() {
  for (const auto& e : fs::recursive_directory_iterator(test::tiny_world().root + "/train/drone"))
    if (e.is_regular_file()) return e.path().string();
  return "";
}

// The tiny world's training config, its schedule replaced by the test's own (whose keys differ
// from base.yaml's cosine).
TrainResult train(const test::TempDir& d, const std::vector<std::string>& overrides, const std::string& resume = "") {
  clear_stop_request();
  const std::string path = d.file("train.yaml");
  if (!fs::exists(path))
    test::write_text(
        path, test::tiny_train_config(d.file("runs")) + "sched: {_delete_: true, type: test_halving, every: 3}\n");
  TrainInvocation inv{path, overrides, "test", resume};
  return run_training(resolve_experiment(path, overrides), inv);
}

// With the schedule from the config file, every family that trains.
const std::vector<std::string> kEveryTrainingPlugin = {"data.type=test_first_views",
                                                       "data.views=2",
                                                       "optim.type=test_signum",
                                                       "optim.lr=1e-3",
                                                       "optim.beta=0.8",
                                                       "model.latent_head.type=test_linear_head",
                                                       "losses.l1.type=test_l1_latent",
                                                       "losses.l1.weight=0.5",
                                                       "train.epochs=3"};

TEST(OutsidePlugins, EachIsListedWithItsDocAndKeys) {
  const std::map<std::string, std::string> plugin = {
      {"optimizer", "test_signum"}, {"scheduler", "test_halving"},   {"hook", "test_preempt"},
      {"loss", "test_l1_latent"},   {"dataset", "test_first_views"}, {"module", "test_linear_head"},
      {"renderer", "test_flat"},    {"prior", "test_constant_edge"}, {"metric", "test_top_only"}};
  ASSERT_EQ(plugin.size(), family_docs().size());  // one of every family
  for (const auto& [family, name] : plugin) {
    SCOPED_TRACE(family);
    const PluginFamily* f = find_family(family);
    ASSERT_NE(f, nullptr);
    const PluginInfo* info = f->find(name);
    ASSERT_NE(info, nullptr);
    EXPECT_TRUE(info->has_factory);
    EXPECT_EQ(info->doc.rfind("test: ", 0), 0u) << info->doc;
    EXPECT_NE(info->source.find("outside_plugins_test.cc"), std::string::npos) << info->source;
  }
  EXPECT_NO_THROW(verify_registries());
  std::vector<std::string> keys;
  for (const KeyDoc& k : find_family("optimizer")->find("test_signum")->schema()) keys.push_back(k.path);
  EXPECT_EQ(keys, (std::vector<std::string>{"lr", "beta", "weight_decay"}));
}

TEST(OutsidePlugins, EachIsConfiguredFromYamlAndAWrongKeyIsNamed) {
  BuildContext ctx;
  auto flat = build_from_yaml<RendererFamily>("type: test_flat\nsize: 8\n", ctx);
  RenderInput in;
  in.images = {some_drone_image()};
  const RenderResult r = flat->render(in);
  EXPECT_EQ(r.image.cols, 8);
  EXPECT_EQ(r.sidecar.at("path"), "test_flat");
  try {
    build_from_yaml<RendererFamily>("type: test_flat\nsise: 8\n", ctx);
    ADD_FAILURE() << "expected an error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sise"), std::string::npos) << e.what();
  }
  try {
    build_from_yaml<PriorFamily>("type: test_constant_edge\nvalue: 7\n", ctx);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("value"), std::string::npos) << e.what();
  }
}

TEST(OutsidePlugins, ThePriorMetricAndRendererWorkWhereThePipelineUsesThem) {
  BuildContext ctx;
  ctx.provide(PriorKindWanted{kPriorEdge});
  auto prior = build_from_yaml<PriorFamily>("type: test_constant_edge\nvalue: 255\n", ctx);
  PriorInput pin;
  pin.bgr = cv::Mat(6, 9, CV_8UC3, cv::Scalar(1, 2, 3));
  const auto map = prior->compute(pin);
  ASSERT_TRUE(map.has_value());
  EXPECT_EQ(cv::countNonZero(map->map), 54);
  BuildContext depth;
  depth.provide(PriorKindWanted{kPriorDepth});
  EXPECT_THROW(build_from_yaml<PriorFamily>("type: test_constant_edge\n", depth), ConfigError);  // edge maps only

  auto metric = build_from_yaml<MetricFamily>("type: test_top_only\n", ctx);
  const torch::Tensor q = torch::eye(3), g = torch::eye(3);
  const RetrievalMetrics m = metric->compute(q, std::vector<int64_t>{0, 1, 2}, g, std::vector<int64_t>{0, 1, 5});
  EXPECT_NEAR(m.r1, 200.0 / 3, 1e-9);
}

// `eval.metric` picks it for dul eval (score_sets is what dul eval, select-t and the validation
// hook score with), and `--metric` for dul eval-descriptors; a scoring flag it does not take is
// named; a metric that cannot pool turns is refused before any descriptor is computed.
TEST(OutsidePlugins, TheMetricIsPickedByEvalMetricAndEvalDescriptors) {
  SetDescriptors set;
  set.name = "";
  for (DescriptorSet* d : {&set.drone, &set.satellite}) {
    d->descriptors = torch::eye(3);
    d->labels = {0, 1, 2};
    d->paths = {"a", "b", "c"};
  }
  set.satellite.labels = {0, 1, 5};
  set.query_drone = set.gallery_drone = set.query_satellite = set.gallery_satellite = {0, 1, 2};
  DatasetEvalOptions o;
  Field<ComponentConfig>::read(parse_yaml("test_top_only", "t.yaml"), o.metric, "eval.metric");
  const DatasetEvalResult r = score_sets({set}, o);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_NEAR(r.rows[0].report.metrics.r1, 200.0 / 3, 1e-9);
  EXPECT_EQ(r.json()["protocol"], "test_top_only");
  EXPECT_EQ(r.rows[0].report.metrics.protocol, "test_top_only");
  EXPECT_EQ(report_json(r.rows[0].report)["backend"], "the metric's own");
  EXPECT_NE(r.markdown().find("Protocol: test_top_only"), std::string::npos) << r.markdown();

  o.descriptors.satellite_turns = 4;
  try {
    build_metric(o);
    ADD_FAILURE() << "expected an error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("satellite_turns is 4"), std::string::npos) << e.what();
  }

  test::TempDir d;
  const std::vector<float> q = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const std::vector<int64_t> ql = {0, 1, 2}, gl = {0, 1, 5};
  write_npy_f32(d.file("q.npy"), q.data(), {3, 3});
  write_npy_i64(d.file("ql.npy"), ql.data(), {3});
  write_npy_i64(d.file("gl.npy"), gl.data(), {3});
  const std::vector<apps::Command> commands = apps::linked_commands(/*lite=*/false);
  const auto run = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {
        "dul",       "eval-descriptors", "--query",          d.file("q.npy"),  "--query-labels", d.file("ql.npy"),
        "--gallery", d.file("q.npy"),    "--gallery-labels", d.file("gl.npy"), "--metric",       "test_top_only",
        "--json",    d.file("m.json")};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    return apps::run_cli(static_cast<int>(argv.size()), argv.data(), commands, {});
  };
  ASSERT_EQ(run({}), 0);
  const auto j = nlohmann::json::parse(test::read_text(d.file("m.json")));
  EXPECT_EQ(j["protocol"], "test_top_only");
  EXPECT_NEAR(j["R@1"].get<double>(), 200.0 / 3, 1e-9);
  ::testing::internal::CaptureStderr();
  const int code = run({"--backend", "faiss_flat"});
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(code, 0);
  EXPECT_NE(err.find("--backend faiss_flat"), std::string::npos) << err;
  EXPECT_NE(err.find("backend"), std::string::npos) << err;
}

// The optimizer, schedule, hook, loss, dataset and module in one run, stopped at step 3 and
// resumed: the end is the uninterrupted run's, bitwise; the checkpoint holds the module's
// weights under its slot and the optimizer's own state.
TEST(OutsidePlugins, TrainTogetherAndResumeBitwise) {
  test::TempDir a, b;
  const TrainResult full = train(a, kEveryTrainingPlugin);
  ASSERT_TRUE(full.completed);
  std::vector<std::string> stopped = kEveryTrainingPlugin;
  stopped.insert(stopped.end(), {"hooks.5.type=test_preempt", "hooks.5.step=3"});
  const TrainResult first = train(b, stopped);
  EXPECT_FALSE(first.completed);
  EXPECT_EQ(first.state.step, 3);
  const TrainResult second = train(b, kEveryTrainingPlugin, "auto");
  ASSERT_TRUE(second.completed);
  EXPECT_EQ(second.state.step, 6);

  const std::string last = list_checkpoints(second.run_dir + "/checkpoints").back();
  std::map<std::string, torch::Tensor> got, want;
  for (auto& [n, t] : load_safetensors(last + "/model.safetensors")) got[n] = t;
  for (auto& [n, t] : load_safetensors(list_checkpoints(full.run_dir + "/checkpoints").back() + "/model.safetensors"))
    want[n] = t;
  ASSERT_EQ(got.size(), want.size());
  for (const auto& [n, t] : want) EXPECT_TRUE(torch::equal(t, got.at(n))) << n;
  std::string names;
  for (const auto& [n, t] : got) names += n + " ";
  EXPECT_NE(names.find("latent_head.conv.weight"), std::string::npos) << names;
  bool momentum = false;
  for (const auto& [n, t] : load_safetensors(last + "/optimizer.safetensors"))
    momentum = momentum || n.find(".momentum") != std::string::npos;
  EXPECT_TRUE(momentum);

  // Two views a place of the tiny world's 4 training places: 8 pairs, 2 batches of 4 an epoch.
  EXPECT_NE(test::read_text(second.run_dir + "/config.yaml").find("test_first_views"), std::string::npos);
}

TEST(OutsidePlugins, ACheckpointOfAnotherOptimizerIsRefusedNamingTheFileAndTheOptimizer) {
  test::TempDir d;
  const std::vector<std::string> adamw = {"train.max_steps=2"};
  ASSERT_TRUE(train(d, adamw).completed);
  std::vector<std::string> signum = {"optim.type=test_signum", "train.max_steps=4"};
  try {
    train(d, signum, "auto");
    ADD_FAILURE() << "expected an error";
  } catch (const FormatError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("optimizer.safetensors"), std::string::npos) << what;
    EXPECT_NE(what.find("'test_signum'"), std::string::npos) << what;
  }
}

TEST(OutsidePlugins, ACommandFromOneFileIsListedAndRuns) {
  const std::vector<apps::Command> commands = apps::linked_commands(/*lite=*/false);
  bool listed = false;
  for (const auto& c : commands) listed = listed || (std::string(c.info.name) == "test-hello" && c.setup);
  EXPECT_TRUE(listed);
  const char* argv[] = {"dul", "test-hello"};
  const int before = greeted;
  EXPECT_EQ(apps::run_cli(2, const_cast<char**>(argv), commands, {}), 0);
  EXPECT_EQ(greeted, before + 1);
}

}  // namespace
}  // namespace dul
