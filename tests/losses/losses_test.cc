#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include <torch/torch.h>

#include "core/error.h"
#include "core/registry/registry.h"
#include "losses/loss.h"
#include "tests/losses/loss_test_util.h"
#include "tests/test_util.h"

namespace dul {
namespace {

// ---- mask ------------------------------------------------------------------------------------

// Two 16 x 16 samples: an edge line at column 8, two semantic regions split between rows 7 and
// 8, depth 0.2 left of column 8 and 0.8 from it on.
LossInputs mask_inputs() {
  LossInputs in;
  in.target_image = torch::zeros({2, 3, 16, 16});
  in.pred_image = torch::zeros({2, 3, 16, 16});
  in.priors = torch::zeros({2, 3, 16, 16});
  in.priors.select(1, 0).select(2, 8).fill_(1.0);
  in.priors.select(1, 1).narrow(1, 0, 8).fill_(0.2);
  in.priors.select(1, 1).narrow(1, 8, 8).fill_(0.6);
  in.priors.select(1, 2).narrow(2, 0, 8).fill_(0.2);
  in.priors.select(1, 2).narrow(2, 8, 8).fill_(0.8);
  in.prior_mask = torch::ones({2, 3});
  return in;
}

TEST(MaskLoss, IsZeroWhereTheMasksAreZero) {
  auto l = make_loss("type: mask\n");
  LossInputs in = mask_inputs();
  // Errors only in the top-left corner, far from every mask (dilations 2, 1, 1).
  in.pred_image.narrow(2, 0, 3).narrow(3, 0, 3).fill_(0.7);
  LogValues log;
  EXPECT_EQ(l->forward(in, log).item<double>(), 0.0);
  EXPECT_GT(log_value(log, "mask/edge_area"), 0.0);
  // An error on the edge line counts.
  in.pred_image.select(3, 8).fill_(0.5);
  log.clear();
  EXPECT_GT(l->forward(in, log).item<double>(), 0.0);
  // Absent priors give empty masks, whatever the error.
  in.pred_image.fill_(0.9);
  in.prior_mask.zero_();
  log.clear();
  EXPECT_EQ(l->forward(in, log).item<double>(), 0.0);
  EXPECT_EQ(log_value(log, "mask/semantic_area"), 0.0);
}

TEST(MaskLoss, NormalisesEachMaskByItsArea) {
  LossInputs in = mask_inputs();
  in.pred_image.select(3, 8).fill_(0.5);  // error 0.5 on column 8, 0 elsewhere
  LogValues log;
  auto l = make_loss(
      "type: mask\nmasks: {edge: 1.0, semantic: 2.0, depth: 1.0}\nedge_dilation: 0\nsemantic_dilation: 0\n"
      "depth_dilation: 0\n");
  // edge: column 8, mean error 0.5. semantic: rows 7 and 8 (32 px), error on 2 px of them:
  // 2 * 0.5 / 32 = 1/32. depth: the forward difference marks column 7, where the error is 0.
  EXPECT_NEAR(l->forward(in, log).item<double>(), 0.5 + 2.0 / 32.0, 1e-6);
  EXPECT_NEAR(log_value(log, "mask/edge"), 0.5, 1e-6);
  EXPECT_NEAR(log_value(log, "mask/semantic_area"), 32.0 / 256.0, 1e-9);
  EXPECT_NEAR(log_value(log, "mask/depth_area"), 16.0 / 256.0, 1e-9);
  EXPECT_NEAR(log_value(log, "mask/depth"), 0.0, 1e-9);

  // Depth dilated by 1: columns 6..8, a third of them in error.
  log.clear();
  auto depth = make_loss("type: mask\nmasks: {depth: 1.0}\ndepth_dilation: 1\n");
  EXPECT_NEAR(depth->forward(in, log).item<double>(), 0.5 / 3.0, 1e-6);
  // Depth 0 is "unknown": a step to 0 is no discontinuity.
  in.priors.select(1, 2).narrow(2, 8, 8).fill_(0.0);
  log.clear();
  EXPECT_EQ(depth->forward(in, log).item<double>(), 0.0);

  // Only the second sample's edge prior is present: the term is that sample's.
  in = mask_inputs();
  in.pred_image[1].select(2, 8).fill_(0.25);
  in.pred_image[0].fill_(1.0);
  in.prior_mask[0][0] = 0.0;
  log.clear();
  auto edge = make_loss("type: mask\nmasks: {edge: 1.0}\nedge_dilation: 0\n");
  EXPECT_NEAR(edge->forward(in, log).item<double>(), 0.25, 1e-6);
}

TEST(MaskLoss, BringsMasksToTheImageSize) {
  LossInputs in = mask_inputs();
  in.priors = torch::nn::functional::interpolate(
      in.priors,
      torch::nn::functional::InterpolateFuncOptions().size(std::vector<int64_t>{32, 32}).mode(torch::kNearest));
  in.pred_image.select(3, 8).fill_(0.5);
  auto l = make_loss("type: mask\nmasks: {edge: 1.0}\nedge_dilation: 0\n");
  LogValues log;
  const double v = l->forward(in, log).item<double>();  // max pooling keeps the thin line
  EXPECT_GT(v, 0.2);
  EXPECT_GT(log_value(log, "mask/edge_area"), 0.0);
  EXPECT_THROW(make_loss("type: mask\nmasks: {edges: 1.0}\n"), ConfigError);
}

// ---- latent ----------------------------------------------------------------------------------

// Predictions whose similarity matrix with the targets e_1, e_2, e_3 is S (rows already unit).
const double kS[3][3] = {{0.8, 0.6, 0.0}, {0.0, 0.6, 0.8}, {0.6, 0.0, 0.8}};

LossInputs similarity_inputs() {
  LossInputs in;
  std::vector<float> p;
  for (const auto& row : kS)
    for (double v : row) p.push_back(static_cast<float>(v * 3.0));  // scaled: normalisation removes it
  in.pred_latent = torch::tensor(p).view({3, 3, 1, 1});
  in.target_latent = torch::eye(3).view({3, 3, 1, 1}) * 2.0;
  return in;
}

// -1/3 sum_i log softmax(S_i. / T)_i, over rows (pred -> target) or columns.
double hand_infonce(double T, bool columns) {
  double total = 0;
  for (int i = 0; i < 3; ++i) {
    double denom = 0;
    for (int j = 0; j < 3; ++j) denom += std::exp((columns ? kS[j][i] : kS[i][j]) / T);
    total += -std::log(std::exp(kS[i][i] / T) / denom);
  }
  return total / 3;
}

TEST(LatentLoss, InfoNceEqualsAHandComputedValueOnA3x3SimilarityMatrix) {
  LossInputs in = similarity_inputs();
  LogValues log;
  auto sym = make_loss("type: latent\nkind: infonce\ntemperature: 0.5\n");
  const double want = 0.5 * (hand_infonce(0.5, false) + hand_infonce(0.5, true));
  EXPECT_NEAR(want, 0.755206580418547, 1e-12);
  EXPECT_NEAR(sym->forward(in, log).item<double>(), want, 1e-5);
  EXPECT_NEAR(log_value(log, "latent/temperature"), 0.5, 1e-6);
  EXPECT_NEAR(log_value(log, "latent/accuracy"), 2.0 / 3.0, 1e-9);  // row 1 prefers target 2
  auto one_way = make_loss("type: latent\ntemperature: 0.5\nsymmetric: false\n");
  EXPECT_NEAR(one_way->forward(in, log).item<double>(), hand_infonce(0.5, false), 1e-5);
  EXPECT_NEAR(hand_infonce(0.5, false), 0.7604563906112533, 1e-12);

  // Samples 0 and 2 show the same place: neither is the other's negative.
  in.labels = torch::tensor({7, 8, 7}, torch::kLong);
  double masked = 0;
  for (int i = 0; i < 3; ++i) {
    double denom = 0;
    for (int j = 0; j < 3; ++j)
      if (j == i || (i != 0 && i != 2) || (j != 0 && j != 2)) denom += std::exp(kS[i][j] / 0.5);
    masked += -std::log(std::exp(kS[i][i] / 0.5) / denom) / 3;
  }
  EXPECT_NEAR(one_way->forward(in, log).item<double>(), masked, 1e-5);
}

TEST(LatentLoss, L1MseAndCosineVariants) {
  LossInputs in = similarity_inputs();
  LogValues log;
  auto l1 = make_loss("type: latent\nkind: l1\n");
  EXPECT_NEAR(l1->forward(in, log).item<double>(), (in.pred_latent - in.target_latent).abs().mean().item<double>(),
              1e-6);
  auto mse = make_loss("type: latent\nkind: mse\n");
  const double m = (in.pred_latent - in.target_latent).pow(2).mean().item<double>();
  EXPECT_NEAR(mse->forward(in, log).item<double>(), m, 1e-6);
  auto cosine = make_loss("type: latent\nkind: cosine\n");
  EXPECT_NEAR(cosine->forward(in, log).item<double>(), 1.0 - (0.8 + 0.6 + 0.8) / 3.0, 1e-6);
  in.pred_latent = in.target_latent * 5;
  EXPECT_NEAR(cosine->forward(in, log).item<double>(), 0.0, 1e-6);
  EXPECT_NEAR(mse->forward(in, log).item<double>(), (16.0 * 4.0) * 3 / 9.0, 1e-5);  // (5t - t)^2, t = 2 I
  EXPECT_TRUE(mse->parameters().empty());
  EXPECT_THROW(make_loss("type: latent\ntemperature: 5\n"), ConfigError);  // above max_temperature
}

TEST(LatentLoss, LearnsTheTemperatureAsLogInverseWithinItsClamp) {
  auto l = make_loss("type: latent\nlearn_temperature: true\ntemperature: 0.1\nmin_temperature: 0.05\n");
  auto params = l->named_parameters();
  ASSERT_EQ(params.size(), 1u);
  auto& scale = params["logit_scale"];
  EXPECT_NEAR(scale.item<double>(), std::log(10.0), 1e-6);
  LossInputs in = similarity_inputs();
  LogValues log;
  l->forward(in, log).backward();
  EXPECT_TRUE(scale.grad().defined());
  {
    torch::NoGradGuard g;
    scale.fill_(10.0);  // T = e^-10, below min_temperature
  }
  log.clear();
  l->forward(in, log);
  EXPECT_NEAR(log_value(log, "latent/temperature"), 0.05, 1e-6);
  EXPECT_NEAR(scale.item<double>(), std::log(20.0), 1e-6);
}

// ---- uncertainty -----------------------------------------------------------------------------

TEST(Uncertainty, GradientWithRespectToSIsOneMinusExpMinusSTimesL) {
  auto u = make_loss("type: uncertainty\ninit_s: 0.3\n");
  ASSERT_TRUE(u->is_combiner());
  u->declare_terms({"swt", "latent"});
  auto params = u->named_parameters();
  ASSERT_EQ(params.size(), 2u);
  ASSERT_TRUE(params.contains("s_swt") && params.contains("s_latent"));
  {
    torch::NoGradGuard g;
    params["s_latent"].fill_(-0.7);
  }
  const double Ls = 2.5, Ll = 0.4;
  LogValues log;
  auto total = u->combine({{"swt", torch::tensor(Ls)}, {"latent", torch::tensor(Ll)}}, log);
  EXPECT_NEAR(total.item<double>(), std::exp(-0.3) * Ls + 0.3 + std::exp(0.7) * Ll - 0.7, 1e-5);
  total.backward();
  EXPECT_NEAR(params["s_swt"].grad().item<double>(), 1.0 - std::exp(-0.3) * Ls, 1e-5);
  EXPECT_NEAR(params["s_latent"].grad().item<double>(), 1.0 - std::exp(0.7) * Ll, 1e-5);
  EXPECT_NEAR(log_value(log, "uncertainty/swt"), Ls, 1e-6);
  EXPECT_NEAR(log_value(log, "uncertainty/s_swt"), 0.3, 1e-6);
  EXPECT_NEAR(log_value(log, "uncertainty/w_swt"), std::exp(-0.3), 1e-6);
  EXPECT_NEAR(log_value(log, "uncertainty/w_latent"), std::exp(0.7), 1e-5);

  // Undeclared terms get their s lazily.
  auto lazy = make_loss("type: uncertainty\n");
  EXPECT_TRUE(lazy->parameters().empty());
  lazy->combine({{"mask", torch::tensor(1.0)}}, log);
  EXPECT_TRUE(lazy->named_parameters().contains("s_mask"));
  EXPECT_EQ(lazy->named_parameters().size(), 1u);
  EXPECT_THROW(lazy->combine({{"mask", torch::ones({2})}}, log), Error);
}

TEST(Uncertainty, TermsNamesWhichTermsItWeighs) {
  auto u = make_loss("type: uncertainty\nterms: [perceptual, swt, mask]\n");
  u->declare_terms({"perceptual", "swt", "mask", "latent"});
  auto params = u->named_parameters();
  EXPECT_EQ(params.size(), 3u);
  EXPECT_FALSE(params.contains("s_latent"));
  EXPECT_TRUE(u->weighs("swt"));
  EXPECT_FALSE(u->weighs("latent"));
  EXPECT_TRUE(make_loss("type: uncertainty\n")->weighs("latent"));  // []: every term
  // A listed term that is not enabled names the key and the enabled terms.
  auto wrong = make_loss("type: uncertainty\nterms: [perceptual, wavelet]\n");
  try {
    wrong->declare_terms({"perceptual", "swt"});
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("losses.uncertainty.terms: 'wavelet'"), std::string::npos) << what;
    EXPECT_NE(what.find("enabled: perceptual, swt"), std::string::npos) << what;
  }
}

// ---- every term through the registry ---------------------------------------------------------

LossInputs full_inputs() {
  torch::manual_seed(5);
  LossInputs in = mask_inputs();
  in.target_image = torch::rand({2, 3, 16, 16}) * 2 - 1;
  in.pred_image = (torch::rand({2, 3, 16, 16}) * 2 - 1).requires_grad_(true);
  in.target_latent = torch::randn({2, 4, 2, 2});
  in.pred_latent = torch::randn({2, 4, 2, 2}).requires_grad_(true);
  in.labels = torch::tensor({1, 2}, torch::kLong);
  return in;
}

TEST(Losses, EveryLossTheSourcesRegisterIsLinked) {
  const auto in_sources = test::registrations_in_sources().at("loss");
  const auto linked = Registry<LossFamily>::instance().names();
  for (const auto& n : in_sources) EXPECT_NE(std::find(linked.begin(), linked.end(), n), linked.end()) << n;
}

// Conformance, for every registered name (a new loss is covered without editing this list):
// it builds from its defaults alone, returns a finite scalar that backward carries to a
// prediction, and its checkpointed parameters round-trip by name.
TEST(Losses, EveryRegisteredLossBuildsFromDefaultsAndItsGradientReachesAPrediction) {
  for (const auto& name : Registry<LossFamily>::instance().names()) {
    SCOPED_TRACE(name);
    auto l = make_loss("type: " + name + "\n");
    LossInputs in = full_inputs();
    LogValues log;
    torch::Tensor v;
    if (l->is_combiner()) {
      l->declare_terms({"a", "b"});
      const auto a = in.pred_image.pow(2).mean(), b = in.pred_latent.pow(2).mean();
      v = l->combine({{"a", a}, {"b", b}}, log);
    } else {
      v = l->forward(in, log);
    }
    ASSERT_EQ(v.dim(), 0);
    ASSERT_TRUE(std::isfinite(v.item<double>()));
    v.backward();
    EXPECT_TRUE(in.pred_image.grad().defined() || in.pred_latent.grad().defined());
    // A fresh build has the same parameter names: what resume loads a checkpoint into.
    auto again = make_loss("type: " + name + "\n");
    if (l->is_combiner()) again->declare_terms({"a", "b"});
    torch::NoGradGuard ng;
    for (const auto& kv : l->named_parameters()) {
      auto* other = again->named_parameters().find(kv.key());
      ASSERT_NE(other, nullptr) << kv.key();
      other->copy_(kv.value());
      EXPECT_TRUE(torch::equal(*other, kv.value())) << kv.key();
    }
  }
}

TEST(Losses, EachBuildsFromYamlAndBackwardReachesExactlyItsLearnableParameters) {
  struct Case {
    std::string yaml;
    std::set<std::string> learnable;
    bool reaches_image, reaches_latent;
  };
  const std::vector<Case> cases = {
      {"type: perceptual\nlayers: [relu1_2, relu2_2]\nweight: 0.5\n", {}, true, false},
      {"type: swt\nwavelet: db2\nlevels: 2\n", {}, true, false},
      {"type: swt\nlearnable: true\n", {"raw_level_weights"}, true, false},
      {"type: mask\n", {}, true, false},
      {"type: latent\nkind: mse\n", {}, false, true},
      {"type: latent\nkind: cosine\n", {}, false, true},
      {"type: latent\nlearn_temperature: true\n", {"logit_scale"}, false, true},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.yaml);
    auto l = make_loss(c.yaml);
    LossInputs in = full_inputs();
    LogValues log;
    auto v = l->forward(in, log);
    ASSERT_EQ(v.dim(), 0);
    EXPECT_TRUE(std::isfinite(v.item<double>()));
    v.backward();
    std::set<std::string> trainable;
    for (const auto& kv : l->named_parameters()) {
      if (kv.value().requires_grad()) {
        trainable.insert(kv.key());
        EXPECT_TRUE(kv.value().grad().defined()) << kv.key();
      } else {
        EXPECT_FALSE(kv.value().grad().defined()) << kv.key();
      }
    }
    EXPECT_EQ(trainable, c.learnable);
    EXPECT_EQ(in.pred_image.grad().defined(), c.reaches_image);
    EXPECT_EQ(in.pred_latent.grad().defined(), c.reaches_latent);
  }
  EXPECT_DOUBLE_EQ(make_loss("type: perceptual\nlayers: [relu1_1]\nweight: 0.5\n")->weight, 0.5);

  // The combiner over the other terms: backward reaches exactly its s_i (and the terms' own).
  auto swt = make_loss("type: swt\nlearnable: true\n");
  auto latent = make_loss("type: latent\n");
  auto u = make_loss("type: uncertainty\n");
  u->declare_terms({"swt", "latent"});
  LossInputs in = full_inputs();
  LogValues log;
  auto total = u->combine({{"swt", swt->forward(in, log)}, {"latent", latent->forward(in, log)}}, log);
  total.backward();
  std::set<std::string> names;
  for (const auto& kv : u->named_parameters()) {
    names.insert(kv.key());
    EXPECT_TRUE(kv.value().grad().defined()) << kv.key();
  }
  EXPECT_EQ(names, (std::set<std::string>{"s_latent", "s_swt"}));
  EXPECT_TRUE(swt->named_parameters()["raw_level_weights"].grad().defined());
  EXPECT_EQ(u->forward(in, log).item<double>(), 0.0);
}

TEST(Losses, MissingInputsAreClearErrors) {
  LossInputs in;
  LogValues log;
  try {
    make_loss("type: swt\n")->forward(in, log);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("pred_image"), std::string::npos) << e.what();
  }
  in.pred_latent = torch::zeros({2, 4, 2, 2});
  in.target_latent = torch::zeros({2, 4, 3, 2});
  EXPECT_THROW(make_loss("type: latent\n")->forward(in, log), Error);
}

}  // namespace
}  // namespace dul
