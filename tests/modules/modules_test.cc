#include <gtest/gtest.h>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include "core/config/yaml_io.h"
#include "core/error.h"
#include "core/io/tensor_io.h"
#include "core/registry/build_context.h"
#include "core/runtime/op_shares.h"
#include "modules/component_keys.h"
#include "modules/lora_layers.h"
#include "modules/model.h"
#include "modules/module_family.h"
#include "modules/provisions.h"
#include "modules/weights.h"
#include "tests/test_util.h"

namespace dul {
namespace {

DiffusionUavLoc tiny_model(const std::string& extra = "") {
  ModelConfig cfg = parse_options<ModelConfig>(parse_yaml("preset: tiny\n" + extra, "t.yaml"), "model");
  BuildContext ctx;
  return DiffusionUavLoc(cfg, ctx);
}

struct Batch {
  torch::Tensor uav, prompt, priors, mask, sat;
};

Batch tiny_batch(int64_t b = 2, int64_t size = 64) {
  torch::manual_seed(5);
  return {torch::rand({b, 3, size, size}) * 2 - 1, torch::rand({b, 3, size, size}) * 2 - 1,
          torch::rand({b, 3, size, size}), torch::ones({b, 3}), torch::rand({b, 3, size, size}) * 2 - 1};
}

TEST(Model, TinyShapes) {
  auto m = tiny_model();
  const Batch x = tiny_batch();
  const TrainOutputs o = m->forward_train(x.uav, x.prompt, x.priors, x.mask, x.sat, {1, 2});
  EXPECT_EQ(o.pred_latent.sizes(), (std::vector<int64_t>{2, 4, 8, 8}));
  EXPECT_EQ(o.target_latent.sizes(), (std::vector<int64_t>{2, 4, 8, 8}));
  EXPECT_EQ(o.pred_image.sizes(), (std::vector<int64_t>{2, 3, 64, 64}));
  EXPECT_LE(o.pred_image.abs().max().item<float>(), 1.0f);  // tanh
  EXPECT_EQ(m->predict_latent(x.uav, x.prompt, x.priors, x.mask).sizes(), (std::vector<int64_t>{2, 4, 8, 8}));
  // The query latent does not depend on the batch it is computed in (fixed inference noise).
  const auto one =
      m->predict_latent(x.uav.slice(0, 1, 2), x.prompt.slice(0, 1, 2), x.priors.slice(0, 1, 2), x.mask.slice(0, 1, 2));
  EXPECT_TRUE(torch::allclose(one[0], m->predict_latent(x.uav, x.prompt, x.priors, x.mask)[1], 1e-5, 1e-5));
}

TEST(Model, ControlNetBlocksSetWhereTheMidFeatureLies) {
  // Two down blocks: the mid feature at half the latent's side; the heads follow.
  auto m = tiny_model("controlnet: {block_out: [32, 64]}\n");
  const Batch x = tiny_batch();
  const TrainOutputs o = m->forward_train(x.uav, x.prompt, x.priors, x.mask, x.sat, {1, 2});
  EXPECT_EQ(o.pred_latent.sizes(), (std::vector<int64_t>{2, 4, 8, 8}));
  EXPECT_EQ(o.pred_image.sizes(), (std::vector<int64_t>{2, 3, 64, 64}));
  const ControlNetOutput f = m->controlnet->forward(torch::zeros({1, 4, 8, 8}), torch::zeros({1}, torch::kLong),
                                                    torch::zeros({1, 77, 64}), torch::zeros({1, 3, 64, 64}));
  EXPECT_EQ(f.mid_feature.sizes(), (std::vector<int64_t>{1, 64, 4, 4}));
  EXPECT_THROW(tiny_model("controlnet: {block_out: [32, 60]}\n"), ConfigError);
}

TEST(Model, GradientsReachOnlyTheTrainableParameters) {
  auto m = tiny_model();
  const Batch x = tiny_batch();
  const TrainOutputs o = m->forward_train(x.uav, x.prompt, x.priors, x.mask, x.sat, {1, 2});
  (o.pred_latent.pow(2).mean() + o.pred_image.pow(2).mean()).backward();
  int64_t trainable = 0, with_grad = 0;
  for (const auto& p : m->named_parameters()) {
    const bool lora = p.key().find(".lora_") != std::string::npos;
    const bool expect_train = lora || p.key().rfind("controlnet.controlnet_cond_embedding.", 0) == 0 ||
                              p.key().rfind("projector.", 0) == 0 || p.key().rfind("cond_encoder.", 0) == 0 ||
                              p.key().rfind("latent_head.", 0) == 0 || p.key().rfind("pixel_decoder.", 0) == 0;
    EXPECT_EQ(p.value().requires_grad(), expect_train) << p.key();
    if (!p.value().requires_grad()) {
      EXPECT_FALSE(p.value().grad().defined()) << p.key();
      continue;
    }
    ++trainable;
    if (p.value().grad().defined() && p.value().grad().abs().sum().item<double>() > 0) ++with_grad;
  }
  // The LoRA B matrices start at zero, so their A matrices get no gradient on the first step.
  EXPECT_GT(with_grad, trainable / 2);
  // The parameter groups hold exactly the trainable tensors.
  int64_t grouped = 0;
  for (const auto& g : m->param_groups()) grouped += static_cast<int64_t>(g.params.size());
  EXPECT_EQ(grouped, trainable);
}

// The condition embedding's last conv starts at zero; frozen (as it was once) it kept the priors
// out of the network for good and g_theta never trained. One step opens it.
TEST(Model, PriorsReachTheControlNetAfterOneStep) {
  auto m = tiny_model();
  const Batch x = tiny_batch();
  auto step = [&] {
    m->zero_grad();
    const TrainOutputs o = m->forward_train(x.uav, x.prompt, x.priors, x.mask, x.sat, {1, 2});
    o.pred_latent.pow(2).mean().backward();
  };
  auto cond_encoder_grad = [&] {
    double g = 0;
    for (const auto& p : m->cond_encoder->parameters())
      g += p.grad().defined() ? p.grad().abs().sum().item<double>() : 0.0;
    return g;
  };
  step();
  EXPECT_EQ(cond_encoder_grad(), 0.0);  // blocked by the zero conv on the first step, as in diffusers
  {
    torch::NoGradGuard ng;
    for (const auto& g : m->param_groups())
      for (auto p : g.params)
        if (p.grad().defined()) p.sub_(p.grad(), 0.5);
  }
  step();
  EXPECT_GT(cond_encoder_grad(), 0.0);
  torch::NoGradGuard ng;
  const auto with = m->predict_latent(x.uav, x.prompt, x.priors, x.mask);
  const auto without = m->predict_latent(x.uav, x.prompt, torch::zeros_like(x.priors), x.mask);
  // Exactly equal while the zero conv blocks the condition; any difference shows it passes now.
  EXPECT_FALSE(torch::equal(with, without));
}

// cond_encoder.presence_planes: false is g_theta as Eq. 9-10 write it, M's 3 channels in; an
// absent prior then reads as zeros. true adds the presence flags as 3 more planes.
TEST(Model, CondEncoderReadsThePapersThreeChannelsWithoutPresencePlanes) {
  torch::NoGradGuard ng;
  auto paper = tiny_model("cond_encoder: {presence_planes: false}");
  auto dul = tiny_model();
  EXPECT_EQ(paper->cond_encoder->parameters().front().size(1), 3);
  EXPECT_EQ(dul->cond_encoder->parameters().front().size(1), 6);
  const Batch x = tiny_batch();
  const torch::Tensor c = paper->cond_encoder->forward(x.priors, x.mask);
  EXPECT_EQ(c.sizes(), x.priors.sizes());
  // Without the planes, a prior marked absent is exactly a zero prior.
  torch::Tensor absent = x.mask.clone();
  absent.index_put_({torch::indexing::Slice(), 1}, 0);
  torch::Tensor zeroed = x.priors.clone();
  zeroed.index_put_({torch::indexing::Slice(), 1}, 0);
  EXPECT_TRUE(
      torch::equal(paper->cond_encoder->forward(x.priors, absent), paper->cond_encoder->forward(zeroed, x.mask)));
}

// controlnet.features: residuals hands the heads the zero convs' outputs (what diffusers'
// ControlNetModel returns); built from scratch they are zeros, so a frozen ControlNet without a
// checkpoint is refused, and a trainable one starts from the same prediction for every input.
TEST(Model, ControlNetResidualFeaturesAreTheZeroConvsOutputs) {
  EXPECT_THROW(tiny_model("controlnet: {features: residuals}"), ConfigError);
  auto m = tiny_model("controlnet: {features: residuals, trainable: true}");
  const Batch x = tiny_batch();
  torch::NoGradGuard ng;
  const torch::Tensor z = m->predict_latent(x.uav, x.prompt, x.priors, x.mask);
  EXPECT_TRUE(torch::allclose(z[0], z[1]));  // zero features: the latent head's bias alone
  const torch::Tensor hidden = tiny_model()->predict_latent(x.uav, x.prompt, x.priors, x.mask);
  EXPECT_FALSE(torch::allclose(hidden[0], hidden[1]));
}

TEST(Model, ParameterReportPerComponent) {
  auto m = tiny_model();
  std::map<std::string, std::pair<int64_t, int64_t>> r;
  for (const auto& [name, total, train] : m->parameter_report()) r[name] = {total, train};
  EXPECT_EQ(r.at("vae").second, 0);
  EXPECT_GT(r.at("controlnet").first, 100000);
  EXPECT_GT(r.at("controlnet").second, 0);  // the LoRA adapters
  EXPECT_LT(r.at("controlnet").second, r.at("controlnet").first / 10);
  EXPECT_EQ(r.at("projector").first, r.at("projector").second);
  EXPECT_EQ(r.at("prompt_encoder").second, 0);
}

TEST(Lora, ZeroBGivesExactlyTheBaseOutputAndMergeIsExact) {
  auto cn = std::dynamic_pointer_cast<ControlNetImpl>(build_component_alone("controlnet", Preset::Tiny));
  torch::manual_seed(3);
  const auto z = torch::randn({1, 4, 8, 8}), t = torch::tensor({500}, torch::kLong), h = torch::randn({1, 5, 64}),
             c = torch::rand({1, 3, 64, 64});
  torch::NoGradGuard ng;
  const auto base = cn->forward(z, t, h, c).mid_feature;
  LoraAdapterImpl lora(cn, {"to_q", "to_k", "to_v", "to_out.0", "proj_in"}, LoraSpec{4, 8.0, 0.0});
  EXPECT_TRUE(torch::equal(cn->forward(z, t, h, c).mid_feature, base));
  for (auto& p : lora.adapter_parameters()) p.normal_(0, 0.05);
  const auto adapted = cn->forward(z, t, h, c).mid_feature;
  EXPECT_FALSE(torch::allclose(adapted, base));
  lora.merge();
  EXPECT_TRUE(torch::allclose(cn->forward(z, t, h, c).mid_feature, adapted, 1e-4, 1e-5));
  lora.unmerge();
  // W + BA - BA is W only up to rounding, which differs between CPUs: compare loosely here...
  const auto unmerged = cn->forward(z, t, h, c).mid_feature;
  EXPECT_TRUE(torch::allclose(unmerged, adapted, 1e-4, 1e-5));
  // ...and exactly below: adapters save and load on their own, bit for bit.
  test::TempDir d;
  lora.save_adapter(d.file("lora.safetensors"));
  for (auto& p : lora.adapter_parameters()) p.zero_();
  lora.load_adapter(d.file("lora.safetensors"));
  EXPECT_TRUE(torch::equal(cn->forward(z, t, h, c).mid_feature, unmerged));
}

// sd15-sized convolutions of one image go to oneDNN directly (modules/lora_layers.cc); their
// output and all three gradients agree with LibTorch's own choice, its im2col path.
TEST(Lora, LargeOneImageConvolutionsAgreeWithLibTorchsPath) {
  torch::manual_seed(5);
  for (int64_t k : {3, 1}) {
    LoraConv2d conv(1280, 1280, k, 1, k / 2);
    const torch::Tensor x = torch::randn({1, 1280, 4, 4}, torch::requires_grad()), g = torch::randn({1, 1280, 4, 4});
    const torch::Tensor y = conv(x);
    const auto grads = torch::autograd::grad({y}, {x, conv->weight, conv->bias}, {g});
    const torch::Tensor ref = torch::conv2d(x, conv->weight, conv->bias, 1, k / 2);
    const auto ref_grads = torch::autograd::grad({ref}, {x, conv->weight, conv->bias}, {g});
    auto close = [](const torch::Tensor& a, const torch::Tensor& b) {
      return (a - b).abs().max().item<double>() <= 1e-5 * b.abs().max().item<double>();
    };
    EXPECT_TRUE(close(y, ref)) << k;
    for (size_t i = 0; i < 3; ++i) EXPECT_TRUE(close(grads[i], ref_grads[i])) << k << " " << i;
    if (!at::hasMKLDNN() || !at::globalContext().userEnabledMkldnn()) continue;
    OpShares ops;  // and the layer took oneDNN
    conv(x.detach());
    bool onednn = false;
    for (const auto& [name, s] : ops.self_seconds()) onednn = onednn || name == "aten::mkldnn_convolution";
    EXPECT_TRUE(onednn) << k;
  }
}

TEST(Weights, SaveAndLoadThroughSafetensorsIsExact) {
  test::TempDir d;
  auto a = tiny_model();
  save_weights(*a, d.file("m.safetensors"));
  torch::manual_seed(99);
  auto b = tiny_model();
  const LoadReport r = load_weights(*b, d.file("m.safetensors"));
  EXPECT_TRUE(r.ok()) << r.summary();
  const auto sa = state_dict(*a), sb = state_dict(*b);
  ASSERT_EQ(sa.size(), sb.size());
  for (size_t i = 0; i < sa.size(); ++i) EXPECT_TRUE(torch::equal(sa[i].second, sb[i].second)) << sa[i].first;
  // A checkpoint that does not fit names the file and the keys.
  auto vae = build_component_alone("vae", Preset::Tiny);
  try {
    load_weights(*vae, d.file("m.safetensors"), LoadOptions{true, "controlnet.", {}});
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(d.file("m.safetensors") + ": does not fit the model"), std::string::npos)
        << e.what();
  }
}

TEST(Weights, VaeAcceptsLegacyAttentionNamesAndConvShapes) {
  test::TempDir d;
  auto vae = build_component_alone("vae", Preset::Tiny);
  NamedTensors legacy;
  for (auto& [name, t] : state_dict(*vae)) {
    std::string n = name;
    torch::Tensor v = t.clone();
    for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
             {".to_q.", ".query."}, {".to_k.", ".key."}, {".to_v.", ".value."}, {".to_out.0.", ".proj_attn."}}) {
      const auto pos = n.find(from);
      if (pos != std::string::npos) {
        n.replace(pos, from.size(), to);
        if (v.dim() == 2) v = v.view({v.size(0), v.size(1), 1, 1});  // as the LDM files store them
      }
    }
    legacy.emplace_back("first_stage_model." + n, v);
  }
  save_safetensors(d.file("legacy.safetensors"), legacy);
  ComponentConfig spec("module", "vae");
  Field<ComponentConfig>::read(parse_yaml("preset: tiny\nweights: " + d.file("legacy.safetensors") + "\n", "t"), spec,
                               "model.vae");
  BuildContext ctx;
  auto loaded = build_component<ModuleFamily>(spec, ctx);
  const auto sa = state_dict(*vae), sb = state_dict(*loaded);
  for (size_t i = 0; i < sa.size(); ++i) EXPECT_TRUE(torch::equal(sa[i].second, sb[i].second)) << sa[i].first;
}

TEST(ControlNet, InitialisesFromAUnetCheckpointAsFromUnet) {
  test::TempDir d;
  torch::manual_seed(1);
  auto donor = build_component_alone("controlnet", Preset::Tiny);
  NamedTensors unet;
  for (auto& [name, t] : state_dict(*donor))
    if (name.rfind("controlnet_", 0) != 0) unet.emplace_back(name, t.clone().normal_());
  unet.emplace_back("up_blocks.0.resnets.0.conv1.weight", torch::zeros({4, 4, 3, 3}));  // a UNet has more
  save_safetensors(d.file("unet.safetensors"), unet);
  ComponentConfig spec("module", "controlnet");
  Field<ComponentConfig>::read(parse_yaml("preset: tiny\ninit_from_unet: " + d.file("unet.safetensors") + "\n", "t"),
                               spec, "c");
  BuildContext ctx;
  auto cn = build_component<ModuleFamily>(spec, ctx);
  std::map<std::string, torch::Tensor> mine;
  for (auto& [n, t] : state_dict(*cn)) mine[n] = t;
  for (auto& [n, t] : unet)
    if (mine.count(n)) EXPECT_TRUE(torch::equal(mine[n], t)) << n;
  EXPECT_EQ(mine.at("controlnet_mid_block.weight").abs().sum().item<float>(), 0.0f);  // zero convs stay zero
}

TEST(NoiseSchedule, MatchesDiffusersDdpm) {
  NoiseScheduleImpl s(NoiseScheduleOptions{});
  EXPECT_NEAR(s.betas()[0].item<float>(), 0.00085f, 1e-9);
  EXPECT_NEAR(s.betas()[999].item<float>(), 0.012f, 1e-8);
  EXPECT_NEAR(s.alphas_cumprod()[0].item<float>(), 0.99914998f, 1e-7);
  EXPECT_NEAR(s.alphas_cumprod()[499].item<float>(), 0.27766946f, 1e-6);
  EXPECT_NEAR(s.alphas_cumprod()[999].item<float>(), 0.00466010f, 1e-7);
  const auto x = torch::ones({2, 1, 2, 2}), n = torch::zeros({2, 1, 2, 2});
  const auto y = s.add_noise(x, n, torch::tensor({0, 999}, torch::kLong));
  EXPECT_NEAR(y[1][0][0][0].item<float>(), std::sqrt(0.00466010f), 1e-6);
}

TEST(Blocks, TimestepEmbeddingMatchesDiffusers) {
  const auto e = timestep_embedding(torch::tensor({1}, torch::kLong), 320);
  EXPECT_NEAR(e[0][0].item<float>(), 0.5403f, 1e-4);
  EXPECT_NEAR(e[0][1].item<float>(), 0.5865f, 1e-4);
  EXPECT_NEAR(e[0][2].item<float>(), 0.6284f, 1e-4);
  EXPECT_NEAR(e[0][160].item<float>(), 0.8415f, 1e-4);
  EXPECT_NEAR(e[0][161].item<float>(), 0.8099f, 1e-4);
  EXPECT_NEAR(e[0][162].item<float>(), 0.7779f, 1e-4);
}

// A spatially constant feature map asks the same question everywhere: without position codes
// every pixel gets the same answer from the tokens, with them each pixel can ask for its own part.
TEST(Blocks, QueryPositionsLetEachPixelAttendToItsOwnTokens) {
  torch::manual_seed(3);
  const torch::Tensor x = torch::randn({1, 32, 1, 1}).expand({1, 32, 4, 4}).contiguous();
  const torch::Tensor tokens = torch::randn({1, 5, 16});
  auto spread = [&](bool positions) {
    torch::manual_seed(4);  // the same weights for both
    Transformer2D t(32, 4, 16, 8, positions);
    torch::NoGradGuard ng;
    const torch::Tensor y = t(x, tokens).flatten(2);  // [1, C, 16]
    return (y - y.mean(2, true)).abs().max().item<double>();
  };
  EXPECT_LT(spread(false), 1e-5);
  EXPECT_GT(spread(true), 1e-3);
  // Codes are in fractions of the grid: the 4x4 code nearest to a 2x2 cell's lies in that cell.
  const torch::Tensor c2 = position_codes(2, 2, 16, torch::kFloat), c4 = position_codes(4, 4, 16, torch::kFloat);
  ASSERT_EQ(c2.sizes(), (torch::IntArrayRef{4, 16}));
  for (int64_t k = 0; k < 4; ++k) {
    const int64_t near = (c4 - c2[k]).pow(2).sum(1).argmin().item<int64_t>();
    EXPECT_EQ((near / 4) / 2 * 2 + (near % 4) / 2, k) << "2x2 cell " << k << ", nearest 4x4 cell " << near;
  }
}

TEST(Parity, PromptEncoderEqualsTorchvisionResNet18) {
  if (!test::have_python_torch()) GTEST_SKIP() << "Debian's python3-torch and python3-torchvision are not installed";
  test::TempDir d;
  ASSERT_EQ(test::run_reference("resnet18.py", {d.file("r18.safetensors")}), 0);
  auto m = std::dynamic_pointer_cast<ResNet18Impl>(build_component_alone("prompt_encoder", Preset::Sd15));
  const LoadReport r = load_weights(*m, d.file("r18.safetensors"), LoadOptions{true, "model.", {}});
  ASSERT_TRUE(r.ok()) << r.summary();
  m->eval();
  std::map<std::string, torch::Tensor> ref;
  for (auto& [n, t] : load_safetensors(d.file("r18.safetensors"))) ref[n] = t;
  torch::NoGradGuard ng;
  const PromptFeatures f = m->forward(ref.at("input"));
  EXPECT_LT((f.spatial - ref.at("layer4")).abs().max().item<float>(), 1e-4);
  EXPECT_LT((m->logits(ref.at("input")) - ref.at("logits")).abs().max().item<float>(), 1e-4);
}

}  // namespace
}  // namespace dul

namespace dul {
namespace {

// The spatial projector: one token per feature-map cell (in raster order) plus the global one,
// each cell's token carrying that cell's position code, so a query with the same code finds it.
TEST(Modules, SpatialProjectorGivesOneTokenPerCellPlusTheGlobalOne) {
  torch::manual_seed(0);
  ProjectorImpl p(ProjectorKind::Spatial, 8, 77, 16, 32, 2, 2, true);
  PromptFeatures f;
  f.spatial = torch::randn({2, 8, 4, 4});
  f.global = f.spatial.mean({2, 3});
  torch::NoGradGuard ng;
  const torch::Tensor t = p.forward(f);
  ASSERT_EQ(t.sizes(), (torch::IntArrayRef{2, 17, 16}));
  EXPECT_EQ(p.tokens(), 0);
  // Moving one cell's feature changes that cell's token only (and no other cell's).
  PromptFeatures g = f;
  g.spatial = f.spatial.clone();
  g.spatial.index_put_({0, torch::indexing::Slice(), 1, 2}, torch::randn({8}));
  const torch::Tensor changed = (p.forward(g) - t).abs().sum(2)[0];
  for (int64_t k = 0; k < 16; ++k) EXPECT_EQ(changed[k].item<double>() > 0, k == 1 * 4 + 2) << "cell " << k;
  // The codes: cell tokens minus their normalised features are the 4x4 position codes.
  ProjectorImpl plain(ProjectorKind::Spatial, 8, 77, 16, 32, 2, 2, false);
  torch::NoGradGuard ng2;
  for (size_t i = 0; i < p.parameters().size(); ++i) plain.parameters()[i].copy_(p.parameters()[i]);
  const torch::Tensor codes = (t - plain.forward(f)).narrow(1, 0, 16)[0];
  EXPECT_TRUE(torch::allclose(codes, position_codes(4, 4, 16, torch::kFloat), 1e-5, 1e-5));
}

// The token width is known only when the model is built (it may come from the ControlNet):
// heads that do not divide it are a config error naming the key, not a silent single head.
TEST(Projector, HeadsThatDoNotDivideTheTokenWidthNameTheKey) {
  ComponentConfig spec("module", "projector");
  Field<ComponentConfig>::read(parse_yaml("preset: tiny\nheads: 3\n", "t"), spec, "model.projector");
  BuildContext ctx;
  ControlNetShape cn;
  cn.cross_attention_dim = 64;
  ctx.provide(cn);
  ctx.provide(PromptFeatureWidth{64});
  try {
    build_component<ModuleFamily>(spec, ctx);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("projector.heads"), std::string::npos) << e.what();
  }
}

// What a component takes from another comes by type, declared beside its registration: built
// without its provider it names what it needs (no preset number stands in), and a factory that
// reads or gives a provision it did not declare is refused.
TEST(Wiring, AComponentWithoutItsProviderNamesWhatItNeeds) {
  ComponentConfig spec("module", "projector");
  Field<ComponentConfig>::read(parse_yaml("preset: tiny\n", "t"), spec, "model.projector");
  BuildContext ctx;
  try {
    build_component<ModuleFamily>(spec, ctx);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("module 'projector' needs the ControlNet's dimensions"), std::string::npos)
        << e.what();
  }
}

struct NoKeys {
  template <class V>
  void visit(V&) {}
};
const Registration<ModuleFamily, NoKeys> kUndeclaredNeed("test_undeclared_need",
                                                         "test: reads the VAE's shape undeclared",
                                                         [](const NoKeys&, BuildContext& ctx) {
                                                           ctx.need<VaeShape>();
                                                           return std::make_shared<torch::nn::Module>();
                                                         });
const Registration<ModuleFamily, NoKeys> kUndeclaredGift("test_undeclared_gift",
                                                         "test: gives the VAE's shape undeclared",
                                                         [](const NoKeys&, BuildContext& ctx) {
                                                           ctx.provide(VaeShape{4, 8});
                                                           return std::make_shared<torch::nn::Module>();
                                                         });

TEST(Wiring, AnUndeclaredNeedOrProvisionIsRefused) {
  for (const char* name : {"test_undeclared_need", "test_undeclared_gift"}) {
    SCOPED_TRACE(name);
    BuildContext ctx;
    ctx.provide(VaeShape{4, 8});
    try {
      build_component<ModuleFamily>(ComponentConfig("module", name), ctx);
      FAIL() << "expected RegistryError";
    } catch (const RegistryError& e) {
      EXPECT_NE(std::string(e.what()).find("module '" + std::string(name) + "'"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("without declaring it"), std::string::npos) << e.what();
    }
  }
}

// `dul weights keys` builds a component's providers first, found from the declarations.
TEST(Wiring, AComponentAloneGetsItsProvidersFromTheirDeclarations) {
  for (const char* name : {"projector", "latent_head", "pixel_decoder", "lora", "text_prompt"}) {
    SCOPED_TRACE(name);
    EXPECT_NE(build_component_alone(name, Preset::Tiny), nullptr);
  }
}

}  // namespace
}  // namespace dul
