#include "modules/prompt_feature_cache.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/config/yaml_io.h"
#include "core/registry/build_context.h"
#include "modules/model.h"

namespace dul {
namespace {

ResNet18 tiny_encoder() {
  torch::manual_seed(3);
  ResNet18 r(std::vector<int64_t>{8, 8, 16, 16}, 10);
  r->eval();
  return r;
}

TEST(PromptFeatureCache, EncodesEachDistinctPromptOnceAndReturnsItsFeatures) {
  ResNet18 enc = tiny_encoder();
  int64_t encoded = 0;
  auto encode = [&](const torch::Tensor& x) {
    encoded += x.size(0);
    torch::NoGradGuard ng;
    return enc(x);
  };
  PromptFeatureCache cache(64 << 20);
  torch::manual_seed(4);
  const torch::Tensor a = torch::rand({3, 3, 64, 64}) * 2 - 1;
  // A batch in which the first prompt comes back turned and the second unchanged.
  const torch::Tensor b = torch::stack({a[0].rot90(1, {1, 2}), a[1], a[2].flip({2}), a[1]});
  const PromptFeatures fa = cache.features(a, encode);
  const PromptFeatures fb = cache.features(b, encode);
  EXPECT_EQ(encoded, 3 + 2);  // a's three, then the turn and the flip; a[1] twice is a hit
  EXPECT_EQ(cache.hits(), 2);
  EXPECT_EQ(cache.misses(), 5);
  torch::NoGradGuard ng;
  const PromptFeatures ra = enc(a), rb = enc(b);
  EXPECT_TRUE(torch::allclose(fa.spatial, ra.spatial, 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(fa.global, ra.global, 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(fb.spatial, rb.spatial, 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(fb.global, rb.global, 1e-5, 1e-6));
  EXPECT_TRUE(torch::equal(fb.spatial[1], fa.spatial[1]));  // the kept row itself
}

TEST(PromptFeatureCache, OverItsBudgetItStillAnswersButKeepsNothingNew) {
  ResNet18 enc = tiny_encoder();
  auto encode = [&](const torch::Tensor& x) {
    torch::NoGradGuard ng;
    return enc(x);
  };
  PromptFeatureCache cache(0);
  const torch::Tensor a = torch::rand({2, 3, 64, 64});
  const PromptFeatures f = cache.features(a, encode);
  EXPECT_EQ(cache.bytes(), 0);
  torch::NoGradGuard ng;
  EXPECT_TRUE(torch::allclose(f.spatial, enc(a).spatial, 1e-5, 1e-6));
  cache.features(a, encode);
  EXPECT_EQ(cache.hits(), 0);
}

// The model with the cache gives what it gives without it, and the projector still trains.
TEST(PromptFeatureCache, TheModelTrainsTheSameWithIt) {
  auto build = [](int64_t mb) {
    ModelConfig cfg = parse_options<ModelConfig>(
        parse_yaml("preset: tiny\nprompt_cache_mb: " + std::to_string(mb) + "\n", "t.yaml"), "model");
    BuildContext ctx;
    torch::manual_seed(11);
    return DiffusionUavLoc(cfg, ctx);
  };
  auto with = build(16), without = build(0);
  ASSERT_NE(with->prompt_cache(), nullptr);
  EXPECT_EQ(without->prompt_cache(), nullptr);
  torch::manual_seed(5);
  const torch::Tensor uav = torch::rand({2, 3, 64, 64}) * 2 - 1, prompt = torch::rand({2, 3, 64, 64}) * 2 - 1;
  const torch::Tensor priors = torch::rand({2, 3, 64, 64}), mask = torch::ones({2, 3}),
                      sat = torch::rand({2, 3, 64, 64}) * 2 - 1;
  for (int pass = 0; pass < 2; ++pass) {  // the second pass reads the cache
    const TrainOutputs a = with->forward_train(uav, prompt, priors, mask, sat, {1, 2});
    const TrainOutputs b = without->forward_train(uav, prompt, priors, mask, sat, {1, 2});
    EXPECT_TRUE(torch::allclose(a.pred_latent, b.pred_latent, 1e-5, 1e-6)) << pass;
    with->zero_grad();
    a.pred_latent.pow(2).mean().backward();
    double g = 0;
    for (const auto& p : with->projector->parameters()) g += p.grad().abs().sum().item<double>();
    EXPECT_GT(g, 0) << pass;
  }
  EXPECT_EQ(with->prompt_cache()->hits(), 2);
}

}  // namespace
}  // namespace dul
