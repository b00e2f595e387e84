#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <torch/torch.h>

#include "losses/swt.h"
#include "tests/losses/loss_test_util.h"

namespace dul {
namespace {

TEST(Swt, FiltersAreOrthonormalQuadratureMirrors) {
  for (Wavelet w : {Wavelet::Haar, Wavelet::Db2}) {
    const auto& f = wavelet_filters(w);
    double sum = 0, sq = 0, hsq = 0, dot = 0;
    for (size_t k = 0; k < f.lo.size(); ++k) {
      sum += f.lo[k];
      sq += f.lo[k] * f.lo[k];
      hsq += f.hi[k] * f.hi[k];
      dot += f.lo[k] * f.hi[k];
    }
    EXPECT_NEAR(sum, std::sqrt(2.0), 1e-12);
    EXPECT_NEAR(sq, 1.0, 1e-12);
    EXPECT_NEAR(hsq, 1.0, 1e-12);
    EXPECT_NEAR(dot, 0.0, 1e-12);
  }
  EXPECT_NEAR(wavelet_filters(Wavelet::Db2).lo[0], 0.48296291314453414, 1e-12);  // PyWavelets' db2 rec_lo
  EXPECT_NEAR(wavelet_filters(Wavelet::Db2).hi[3], -0.48296291314453414, 1e-12);
}

TEST(Swt, PerfectReconstructionForHaarAndDb2AtSeveralLevels) {
  torch::manual_seed(1);
  const auto x = torch::rand({2, 3, 32, 24}, torch::kDouble) * 2 - 1;
  for (Wavelet w : {Wavelet::Haar, Wavelet::Db2}) {
    for (int levels : {1, 2, 3, 4}) {
      const auto c = swt2(x, w, levels);
      ASSERT_EQ(c.details.size(), static_cast<size_t>(levels));
      EXPECT_EQ(c.approx.sizes(), x.sizes());
      EXPECT_EQ(c.details.back().hh.sizes(), x.sizes());
      const double err = (iswt2(c, w) - x).abs().max().item<double>();
      EXPECT_LT(err, 1e-10) << "levels " << levels;
    }
  }
  // Float too, and a periodic extension wider than the image (db2 at level 4 needs 24 px > 16).
  const auto xf = torch::rand({1, 2, 16, 16});
  for (Wavelet w : {Wavelet::Haar, Wavelet::Db2}) {
    const double err = (iswt2(swt2(xf, w, 4), w) - xf).abs().max().item<double>();
    EXPECT_LT(err, 1e-5);
  }
}

// x[i][j] = 4 i + j + 1 (1..16 row by row). Orthonormal Haar, lo = [1, 1] / sqrt 2,
// hi = [1, -1] / sqrt 2, as correlations with periodic wrap: with a_ij = x[i][j], the level-1
// bands are LL = (a_ij + a_i,j+1 + a_i+1,j + a_i+1,j+1) / 2, LH = (a_ij + a_i,j+1 - a_i+1,j -
// a_i+1,j+1) / 2 (high-pass along the height), HL = (a_ij - a_i,j+1 + a_i+1,j - a_i+1,j+1) / 2,
// HH = (a_ij - a_i,j+1 - a_i+1,j + a_i+1,j+1) / 2, indices mod 4; level 2 does the same on
// level 1's LL with steps of 2.
TEST(Swt, HaarCoefficientsOfA4x4ImageMatchHandComputedValues) {
  const auto x = torch::arange(1, 17, torch::kDouble).view({1, 1, 4, 4});
  const auto c = swt2(x, Wavelet::Haar, 2);
  auto expect = [](const torch::Tensor& got, std::vector<double> want, const char* what) {
    const auto w = torch::tensor(want, torch::kDouble).view({1, 1, 4, 4});
    EXPECT_TRUE(torch::allclose(got, w, 0, 1e-12)) << what << "\n" << got << "\nexpected\n" << w;
  };
  // Level 1. Row sums of neighbours: 8r+3, 8r+5, 8r+7 and (wrapping) 8r+5.
  const auto ll1 = swt2(x, Wavelet::Haar, 1).approx;
  expect(ll1, {7, 9, 11, 9, 15, 17, 19, 17, 23, 25, 27, 25, 15, 17, 19, 17}, "LL1");
  expect(c.details[0].lh, {-4, -4, -4, -4, -4, -4, -4, -4, -4, -4, -4, -4, 12, 12, 12, 12}, "LH1");
  expect(c.details[0].hl, {-1, -1, -1, 3, -1, -1, -1, 3, -1, -1, -1, 3, -1, -1, -1, 3}, "HL1");
  expect(c.details[0].hh, std::vector<double>(16, 0.0), "HH1");
  // Level 2 on LL1 with steps of 2: the approximation is 4 x the mean 8.5 everywhere.
  expect(c.approx, std::vector<double>(16, 34.0), "LL2");
  expect(c.details[1].lh, {-16, -16, -16, -16, 0, 0, 0, 0, 16, 16, 16, 16, 0, 0, 0, 0}, "LH2");
  expect(c.details[1].hl, {-4, 0, 4, 0, -4, 0, 4, 0, -4, 0, 4, 0, -4, 0, 4, 0}, "HL2");
  expect(c.details[1].hh, std::vector<double>(16, 0.0), "HH2");
}

TEST(Swt, CommutesWithCircularShifts) {
  torch::manual_seed(2);
  const auto x = torch::rand({1, 1, 32, 32}, torch::kDouble);
  for (Wavelet w : {Wavelet::Haar, Wavelet::Db2}) {
    const auto a = swt2(x, w, 3), b = swt2(torch::roll(x, {1, 3}, {2, 3}), w, 3);
    for (int j = 0; j < 3; ++j) {
      const auto& da = a.details[static_cast<size_t>(j)];
      const auto& db = b.details[static_cast<size_t>(j)];
      for (auto [p, q] : {std::pair{da.lh, db.lh}, std::pair{da.hl, db.hl}, std::pair{da.hh, db.hh}})
        EXPECT_LT((torch::roll(p, {1, 3}, {2, 3}) - q).abs().max().item<double>(), 1e-12);
    }
  }
}

// Mean L1 between the detail bands of a and b, summed over levels: the SWT loss with unit
// weights (up to the 1/3 of the band mean)...
double swt_detail_l1(const torch::Tensor& a, const torch::Tensor& b, int levels) {
  const auto c = swt2(a - b, Wavelet::Haar, levels);
  double s = 0;
  for (const auto& d : c.details) s += (d.lh.abs().mean() + d.hl.abs().mean() + d.hh.abs().mean()).item<double>();
  return s;
}

// ... and the same with a small decimated Haar DWT (same filters, stride 2, no padding needed
// for even sizes).
double dwt_detail_l1(const torch::Tensor& a, const torch::Tensor& b, int levels) {
  const double s2 = 1.0 / std::sqrt(2.0);
  const auto lo = torch::tensor({s2, s2}, torch::kDouble), hi = torch::tensor({s2, -s2}, torch::kDouble);
  const auto bank =
      torch::stack({torch::outer(lo, lo), torch::outer(hi, lo), torch::outer(lo, hi), torch::outer(hi, hi)})
          .unsqueeze(1);
  auto x = a - b;  // linear, like the SWT
  double s = 0;
  for (int j = 0; j < levels; ++j) {
    const auto c = torch::nn::functional::conv2d(x, bank, torch::nn::functional::Conv2dFuncOptions().stride(2));
    s += (c.select(1, 1).abs().mean() + c.select(1, 2).abs().mean() + c.select(1, 3).abs().mean()).item<double>();
    x = c.narrow(1, 0, 1);
  }
  return s;
}

// The shift test. The DWT's coefficients are a subsample of the SWT's (every 2^j-th position at
// level j), so on content with no relation to the DWT's grid both losses of a 1-px shift are,
// on average, the same fraction of their value on unrelated images. What differs is the
// dependence on the grid: with periodic boundaries the SWT loss depends only on the two images'
// relative position, the decimated DWT's also on where the content sits on its 2^L grid. Content
// aligned to that grid (8 x 8 blocks, like buildings or fields in an orthophoto, with a light
// texture) hardly shows in the DWT's detail bands until it moves by one pixel: there the DWT loss
// of a 1-px shift exceeds that of unrelated images several times, while the SWT's stays a
// fraction of it, at every grid phase.
TEST(Swt, ALossOnAOnePixelShiftIsSmallRelativeToUnrelatedImagesUnlikeADecimatedDwt) {
  torch::manual_seed(3);
  auto image = [] {
    auto b = torch::rand({1, 1, 8, 8}, torch::kDouble).repeat_interleave(8, 2).repeat_interleave(8, 3);  // 64 x 64
    return b * 2 - 1 + 0.05 * (torch::rand({1, 1, 64, 64}, torch::kDouble) * 2 - 1);
  };
  const auto x = image(), y = image(), shifted = torch::roll(x, 1, 3);
  const int L = 3;
  const double swt_ratio = swt_detail_l1(x, shifted, L) / swt_detail_l1(x, y, L);
  const double dwt_ratio = dwt_detail_l1(x, shifted, L) / dwt_detail_l1(x, y, L);
  EXPECT_LT(swt_ratio, 0.6);
  EXPECT_GT(dwt_ratio, 2.0);
  EXPECT_LT(swt_ratio, 0.2 * dwt_ratio) << "swt " << swt_ratio << ", dwt " << dwt_ratio;
  // Over the 8 grid phases: the SWT ratio is constant, the DWT's varies by a large factor.
  double dmin = 1e9, dmax = 0;
  for (int k = 0; k < 8; ++k) {
    const auto xk = torch::roll(x, k, 3), sk = torch::roll(shifted, k, 3), yk = torch::roll(y, k, 3);
    EXPECT_NEAR(swt_detail_l1(xk, sk, L) / swt_detail_l1(xk, yk, L), swt_ratio, 1e-9) << k;
    const double r = dwt_detail_l1(xk, sk, L) / dwt_detail_l1(xk, yk, L);
    dmin = std::min(dmin, r);
    dmax = std::max(dmax, r);
  }
  EXPECT_GT(dmax / dmin, 5.0);
}

TEST(Swt, LossMatchesItsFormulaAndLearnsPositiveLevelWeights) {
  torch::manual_seed(4);
  LossInputs in;
  in.pred_image = torch::rand({2, 3, 16, 16}) * 2 - 1;
  in.target_image = torch::rand({2, 3, 16, 16}) * 2 - 1;
  auto fixed = make_loss("type: swt\nwavelet: db2\nlevels: 2\nlevel_weights: [0.5, 2.0]\n");
  LogValues log;
  const double v = fixed->forward(in, log).item<double>();
  const auto c = swt2(in.pred_image, Wavelet::Db2, 2), t = swt2(in.target_image, Wavelet::Db2, 2);
  double want = 0;
  for (int j = 0; j < 2; ++j) {
    const auto& p = c.details[static_cast<size_t>(j)];
    const auto& q = t.details[static_cast<size_t>(j)];
    const double lj =
        ((p.lh - q.lh).abs().mean() + (p.hl - q.hl).abs().mean() + (p.hh - q.hh).abs().mean()).item<double>() / 3;
    want += (j == 0 ? 0.5 : 2.0) * lj;
  }
  EXPECT_NEAR(v, want, 1e-5);
  EXPECT_TRUE(has_log(log, "swt/level2"));
  EXPECT_TRUE(fixed->parameters().empty());

  auto learned = make_loss("type: swt\nlevels: 3\nlearnable: true\nlevel_weights: [1, 2, 3]\nmean_one: false\n");
  auto params = learned->named_parameters();
  ASSERT_EQ(params.size(), 1u);
  ASSERT_TRUE(params.contains("raw_level_weights"));
  EXPECT_TRUE(
      torch::allclose(torch::softplus(params["raw_level_weights"]), torch::tensor({1.0f, 2.0f, 3.0f}), 1e-5, 1e-5));
  // Even a strongly negative raw value gives a positive weight.
  {
    torch::NoGradGuard g;
    params["raw_level_weights"].fill_(-30);
  }
  LogValues l2;
  learned->forward(in, l2);
  for (const auto& [k, val] : l2)
    if (k.rfind("swt/w", 0) == 0) EXPECT_GT(val, 0.0) << k;
}

}  // namespace
}  // namespace dul
