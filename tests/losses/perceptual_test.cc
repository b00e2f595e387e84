#include <gtest/gtest.h>

#include <iostream>

#include <torch/torch.h>

#include "core/error.h"
#include "core/io/tensor_io.h"
#include "losses/perceptual.h"
#include "tests/losses/loss_test_util.h"
#include "tests/test_util.h"

namespace dul {
namespace {

std::shared_ptr<PerceptualLoss> make_perceptual(const std::string& yaml) {
  auto l = std::dynamic_pointer_cast<PerceptualLoss>(make_loss("type: perceptual\n" + yaml));
  EXPECT_TRUE(l);
  return l;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(Perceptual, LayerIndicesFollowTorchvision) {
  EXPECT_EQ(PerceptualLoss::layer_index("conv1_1"), 0);
  EXPECT_EQ(PerceptualLoss::layer_index("relu1_2"), 3);
  EXPECT_EQ(PerceptualLoss::layer_index("relu2_2"), 8);
  EXPECT_EQ(PerceptualLoss::layer_index("relu3_3"), 15);
  EXPECT_EQ(PerceptualLoss::layer_index("relu4_3"), 22);
  EXPECT_EQ(PerceptualLoss::layer_index("relu5_3"), 29);
  EXPECT_EQ(PerceptualLoss::layer_index("pool5"), 30);
  EXPECT_THROW(PerceptualLoss::layer_index("relu6_1"), Error);
}

TEST(Perceptual, NetworkHasTorchvisionNamesShapesAndIsFrozen) {
  auto l = make_perceptual("");
  std::vector<std::string> names;
  for (const auto& kv : l->named_parameters()) {
    names.push_back(kv.key());
    EXPECT_FALSE(kv.value().requires_grad()) << kv.key();
  }
  // Up to relu4_3 (features.22): the convs at 0, 2, 5, 7, 10, 12, 14, 17, 19, 21.
  const std::vector<std::string> want = {
      "features.0.weight",  "features.0.bias",    "features.2.weight",  "features.2.bias",    "features.5.weight",
      "features.5.bias",    "features.7.weight",  "features.7.bias",    "features.10.weight", "features.10.bias",
      "features.12.weight", "features.12.bias",   "features.14.weight", "features.14.bias",   "features.17.weight",
      "features.17.bias",   "features.19.weight", "features.19.bias",   "features.21.weight", "features.21.bias"};
  EXPECT_EQ(names, want);
  EXPECT_EQ(l->named_parameters()["features.21.weight"].sizes(), (std::vector<int64_t>{512, 512, 3, 3}));

  // With relu5_3 the last block's convs appear too.
  auto deep = make_perceptual("layers: [relu5_3]\n");
  EXPECT_TRUE(deep->named_parameters().contains("features.28.weight"));
  EXPECT_EQ(deep->named_parameters().size(), 26u);
}

TEST(Perceptual, LayerOutputsHaveTheExpectedShapes) {
  auto l = make_perceptual("layers: [relu1_2, relu2_2, relu3_3, relu4_3, pool4, conv5_1]\n");
  torch::NoGradGuard g;
  const auto f = l->features(torch::rand({2, 3, 64, 48}) * 2 - 1);
  ASSERT_EQ(f.size(), 6u);
  EXPECT_EQ(f[0].sizes(), (std::vector<int64_t>{2, 64, 64, 48}));
  EXPECT_EQ(f[1].sizes(), (std::vector<int64_t>{2, 128, 32, 24}));
  EXPECT_EQ(f[2].sizes(), (std::vector<int64_t>{2, 256, 16, 12}));
  EXPECT_EQ(f[3].sizes(), (std::vector<int64_t>{2, 512, 8, 6}));
  EXPECT_EQ(f[4].sizes(), (std::vector<int64_t>{2, 512, 4, 3}));
  EXPECT_EQ(f[5].sizes(), (std::vector<int64_t>{2, 512, 4, 3}));
  EXPECT_GE(f[0].min().item<double>(), 0.0);  // after a ReLU
}

TEST(Perceptual, MatchesTorchvisionVgg16) {
  if (!test::have_python_torch()) GTEST_SKIP() << test::reference_python() + " lacks torch or torchvision";
  test::TempDir tmp;
  ASSERT_EQ(test::run_reference("vgg16_features.py", {tmp.path()}), 0);
  auto l = make_perceptual("weights: " + tmp.file("weights.safetensors") + "\n");
  std::map<std::string, torch::Tensor> ref;
  for (auto& [k, v] : load_safetensors(tmp.file("io.safetensors"))) ref[k] = v;
  torch::NoGradGuard g;
  const auto f = l->features(ref.at("input"));
  for (size_t i = 0; i < f.size(); ++i) {
    const auto& name = l->layer_names()[i];
    const auto& want = ref.at(name);
    ASSERT_EQ(f[i].sizes(), want.sizes()) << name;
    const double abs_diff = (f[i] - want).abs().max().item<double>();
    const double rel = abs_diff / want.abs().max().item<double>();
    std::cout << "[ parity ] " << name << ": max |diff| " << abs_diff << ", relative to max |ref| " << rel << "\n";
    EXPECT_LT(rel, 1e-4) << name;
  }
  // The comparison is not vacuous: random weights are far off.
  const auto r = make_perceptual("layers: [relu1_2]\n")->features(ref.at("input"));
  EXPECT_GT((r[0] - ref.at("relu1_2")).abs().max().item<double>(), 1e-2 * ref.at("relu1_2").abs().max().item<double>());
}

TEST(Perceptual, LoadsWeightsUnderAModuleOrVggPrefix) {
  auto a = make_perceptual("layers: [relu2_1]\n");
  NamedTensors saved;
  for (const auto& kv : a->named_parameters()) saved.emplace_back("module.vgg." + kv.key(), kv.value() + 1);
  saved.emplace_back("module.vgg.classifier.0.weight", torch::zeros({4, 4}));  // ignored
  test::TempDir tmp;
  save_safetensors(tmp.file("w.safetensors"), saved);
  auto b = make_perceptual("layers: [relu2_1]\nweights: " + tmp.file("w.safetensors") + "\n");
  for (const auto& kv : b->named_parameters())
    EXPECT_TRUE(torch::equal(kv.value(), a->named_parameters()[kv.key()] + 1)) << kv.key();
}

TEST(Perceptual, AWeightsFileWithAMissingOrMisshapenTensorIsAnErrorNamingFileAndKey) {
  auto a = make_perceptual("layers: [relu2_2]\n");
  test::TempDir tmp;
  NamedTensors missing, misshapen;
  for (const auto& kv : a->named_parameters()) {
    if (kv.key() != "features.5.bias") missing.emplace_back(kv.key(), kv.value());
    misshapen.emplace_back(kv.key(), kv.key() == "features.7.weight" ? torch::zeros({128, 64, 3, 3}) : kv.value());
  }
  save_safetensors(tmp.file("missing.safetensors"), missing);
  save_safetensors(tmp.file("misshapen.safetensors"), misshapen);
  try {
    make_perceptual("layers: [relu2_2]\nweights: " + tmp.file("missing.safetensors") + "\n");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_TRUE(contains(e.what(), tmp.file("missing.safetensors"))) << e.what();
    EXPECT_TRUE(contains(e.what(), "'features.5.bias'")) << e.what();
  }
  try {
    make_perceptual("layers: [relu2_2]\nweights: " + tmp.file("misshapen.safetensors") + "\n");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_TRUE(contains(e.what(), tmp.file("misshapen.safetensors"))) << e.what();
    EXPECT_TRUE(contains(e.what(), "'features.7.weight'")) << e.what();
    EXPECT_TRUE(contains(e.what(), "[128, 64, 3, 3]")) << e.what();
    EXPECT_TRUE(contains(e.what(), "[128, 128, 3, 3]")) << e.what();
  }
  EXPECT_THROW(make_perceptual("layers: [relu9_9]\n"), ConfigError);
  EXPECT_THROW(make_perceptual("layers: [relu1_2]\nlayer_weights: [1, 2]\n"), ConfigError);
}

TEST(Perceptual, IsZeroForEqualImagesAndReachesOnlyThePrediction) {
  auto l = make_perceptual("layers: [relu1_2, relu2_2]\nlayer_weights: [1.0, 0.5]\n");
  LossInputs in;
  in.target_image = torch::rand({1, 3, 32, 32}) * 2 - 1;
  in.pred_image = in.target_image.clone().requires_grad_(true);
  LogValues log;
  EXPECT_NEAR(l->forward(in, log).item<double>(), 0.0, 1e-7);
  in.pred_image = (torch::rand({1, 3, 32, 32}) * 2 - 1).requires_grad_(true);
  log.clear();
  auto v = l->forward(in, log);
  const auto f = l->features(in.pred_image), t = l->features(in.target_image);
  const double want = ((f[0] - t[0]).abs().mean() + 0.5 * (f[1] - t[1]).abs().mean()).item<double>();
  EXPECT_NEAR(v.item<double>(), want, 1e-5);
  EXPECT_TRUE(has_log(log, "perceptual/relu2_2"));
  v.backward();
  EXPECT_TRUE(in.pred_image.grad().defined());
  for (const auto& p : l->parameters()) EXPECT_FALSE(p.grad().defined());
}

}  // namespace
}  // namespace dul
