#include "retrieval/baselines.h"

#include <gtest/gtest.h>

#include <torch/torch.h>

namespace dul {
namespace {

namespace F = torch::nn::functional;

DroneBatch batch() {
  DroneBatch b;
  b.image = torch::rand({2, 3, 64, 64}) * 2 - 1;
  b.prompt = torch::rand({2, 3, 64, 64}) * 2 - 1;
  b.label = torch::tensor({0, 1});
  return b;
}

// The prompt rows describe the query's visual prompt, through the same code as the UAV rows.
TEST(Baselines, PromptRawPixelsDescribeThePromptNotTheUavImage) {
  const DroneBatch b = batch();
  RawPixelDescriber uav(16), prompt(16, BaselineInput::Prompt);
  EXPECT_FALSE(uav.needs_prompt());
  EXPECT_TRUE(prompt.needs_prompt());
  const torch::Tensor want = F::adaptive_avg_pool2d(b.prompt, F::AdaptiveAvgPool2dFuncOptions({16, 16})).flatten(1);
  EXPECT_TRUE(torch::allclose(prompt.drone(b), want));
  EXPECT_TRUE(torch::allclose(uav.drone(b),
                              F::adaptive_avg_pool2d(b.image, F::AdaptiveAvgPool2dFuncOptions({16, 16})).flatten(1)));
  SatelliteBatch s;
  s.image = b.image;
  s.label = b.label;
  EXPECT_TRUE(torch::allclose(prompt.satellite(s), uav.satellite(s)));  // satellites are described alike
  EXPECT_EQ(prompt.drone(b).size(1), 3 * 16 * 16);
}

// Mean-centred pixels: each row has zero mean, so a brightness offset of the view changes nothing.
TEST(Baselines, CentredRawPixelsIgnoreAGlobalOffset) {
  const DroneBatch b = batch();
  RawPixelDescriber centred(8, BaselineInput::Prompt, true);
  const torch::Tensor d = centred.drone(b);
  EXPECT_LT(d.mean(1).abs().max().item<float>(), 1e-6);
  DroneBatch brighter = b;
  brighter.prompt = b.prompt + 0.3;
  EXPECT_TRUE(torch::allclose(centred.drone(brighter), d, 1e-5, 1e-5));
}

// Each view minus its own mean over the set: an offset that every satellite shares (another
// sensor) no longer decides the nearest neighbour, and each view's rows are unit length again.
TEST(Baselines, CentringEachViewRemovesWhatTheViewShares) {
  torch::manual_seed(3);
  const torch::Tensor places = torch::randn({4, 16});
  SetDescriptors s;
  s.drone.descriptors = F::normalize(places, F::NormalizeFuncOptions().dim(1));
  // The satellites: the same places plus a large offset common to all of them.
  s.satellite.descriptors = F::normalize(places + 4.0 * torch::ones({1, 16}) + 0.05 * torch::randn({4, 16}),
                                         F::NormalizeFuncOptions().dim(1));
  const auto nearest = [](const SetDescriptors& x) {
    return x.drone.descriptors.mm(x.satellite.descriptors.t()).argmax(1);
  };
  const std::vector<SetDescriptors> centred = centre_each_view({s});
  ASSERT_EQ(centred.size(), 1U);
  EXPECT_TRUE(torch::equal(nearest(centred[0]), torch::arange(4)));
  for (const DescriptorSet* view : {&centred[0].drone, &centred[0].satellite})
    EXPECT_TRUE(torch::allclose(view->descriptors.norm(2, 1), torch::ones({4}), 1e-5, 1e-5));
}

}  // namespace
}  // namespace dul
