// Descriptors at several turns (retrieval/turns.h) and their pooled scoring
// (retrieval/pooled_scoring.h).
#include <gtest/gtest.h>

#include <torch/torch.h>
#include <opencv2/imgproc.hpp>

#include "datasets/image_turns.h"
#include "retrieval/evaluator.h"
#include "retrieval/pooled_scoring.h"
#include "retrieval/scoring.h"
#include "retrieval/turns.h"

namespace dul {
namespace {

cv::Mat pattern() {
  cv::Mat img(48, 48, CV_32FC3, cv::Scalar(0.2, 0.3, 0.4));
  cv::rectangle(img, cv::Rect(6, 10, 20, 8), cv::Scalar(0.9, 0.1, 0.5), cv::FILLED);
  cv::circle(img, cv::Point(32, 34), 7, cv::Scalar(0.1, 0.8, 0.2), cv::FILLED);
  return img;
}

torch::Tensor to_tensor(const cv::Mat& m) {
  return torch::from_blob(m.data, {m.rows, m.cols, 3}, torch::kFloat).permute({2, 0, 1}).unsqueeze(0).clone();
}

TEST(Turns, TensorAndOpenCvTurnsAgree) {
  const cv::Mat img = pattern();
  for (double deg : {90.0, 30.0, -45.0, 200.0}) {
    const torch::Tensor a = to_tensor(turn_image(img, deg)), b = turn_images(to_tensor(img), deg);
    // The centre, away from the border's two reflection rules.
    const auto ca = a.slice(2, 8, 40).slice(3, 8, 40), cb = b.slice(2, 8, 40).slice(3, 8, 40);
    EXPECT_LT((ca - cb).abs().mean().item<double>(), 0.02) << deg;
  }
  // A quarter turn counter-clockwise on screen is torch's rot90 over (H, W).
  const torch::Tensor q = turn_images(to_tensor(img), 90);
  EXPECT_LT((q - torch::rot90(to_tensor(img), 1, {2, 3})).abs().max().item<double>(), 1e-4);
  EXPECT_EQ(turn_angles(4), (std::vector<double>{0, 90, 180, 270}));
}

TEST(Turns, PooledScoringIsTheBestPairOfVariantsAndOneVariantIsTheEvaluator) {
  torch::manual_seed(3);
  const int64_t nq = 7, ng = 5, vq = 3, vg = 2, d = 6;
  const torch::Tensor q = l2_normalize(torch::randn({nq * vq, d})), g = l2_normalize(torch::randn({ng * vg, d}));
  const torch::Tensor s = pooled_scores(q, vq, g, vg);
  for (int64_t i = 0; i < nq; ++i)
    for (int64_t j = 0; j < ng; ++j) {
      double best = -2;
      for (int64_t a = 0; a < vq; ++a)
        for (int64_t b = 0; b < vg; ++b) best = std::max(best, torch::dot(q[i * vq + a], g[j * vg + b]).item<double>());
      EXPECT_NEAR(s[i][j].item<double>(), best, 1e-6);
    }
  const std::vector<int64_t> ql = {0, 1, 2, 3, 4, 0, 1}, gl = {0, 1, 2, 3, 4};
  const torch::Tensor q1 = l2_normalize(torch::randn({nq, d})), g1 = l2_normalize(torch::randn({ng, d}));
  const EvalReport plain = evaluate(q1, ql, g1, gl, Protocol::official);
  const EvalReport pooled = evaluate_pooled(q1, 1, ql, g1, 1, gl, Protocol::official);
  EXPECT_DOUBLE_EQ(plain.metrics.r1, pooled.metrics.r1);
  EXPECT_DOUBLE_EQ(plain.metrics.ap, pooled.metrics.ap);
  EXPECT_DOUBLE_EQ(plain.metrics.r5, pooled.metrics.r5);
  EXPECT_THROW(evaluate_pooled(q, 2, ql, g, vg, gl, Protocol::official), Error);
}

// A describer of the satellite image's pixels: turning its prompt lets it find a turned twin.
class PixelsOfBoth : public Describer {
 public:
  torch::Tensor drone(const DroneBatch& b) override { return b.prompt.flatten(1); }
  torch::Tensor satellite(const SatelliteBatch& b) override { return b.image.flatten(1); }
  bool needs_prompt() const override { return true; }
};

TEST(Turns, TurnedDescriberGivesEveryTurnItemMajor) {
  const torch::Tensor img = to_tensor(pattern());
  DroneBatch db;
  db.prompt = turn_images(img, 60);
  db.image = db.priors = torch::zeros({1, 3, 8, 8});
  SatelliteBatch sb;
  sb.image = img;
  TurnedDescriber t(std::make_shared<PixelsOfBoth>(), TurnedInput::Prompt, 12, true);
  EXPECT_EQ(t.drone_variants(), 24);
  EXPECT_EQ(t.satellite_variants(), 1);
  const torch::Tensor v = l2_normalize(t.drone(db)), s = l2_normalize(t.satellite(sb));
  ASSERT_EQ(v.size(0), 24);
  // The prompt turned back by 300 degrees (= -60) is the best match.
  EXPECT_EQ(torch::mv(v, s[0]).argmax().item<int64_t>(), 10);
}

}  // namespace
}  // namespace dul
