// The columnar plane model counts exactly as PCL's own plane model, so the RANSAC that
// geometry/ground_plane.cc runs finds what pcl::SACSegmentation finds, bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "geometry/plane_inlier_count.h"

namespace dul {
namespace {

// A ground of `n` points with noise of the threshold's size and, above it, as many again of
// "buildings": half the points lie near the thresholds below.
pcl::PointCloud<pcl::PointXYZ>::Ptr noisy_ground(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uv(-40.0F, 40.0F), noise(-0.4F, 0.4F), height(0.5F, 12.0F);
  pcl::PointCloud<pcl::PointXYZ>::Ptr c(new pcl::PointCloud<pcl::PointXYZ>);
  for (int i = 0; i < n; ++i) {
    const float u = uv(rng), v = uv(rng);
    c->push_back(pcl::PointXYZ(u, v, 0.05F * u - 0.02F * v + 3.0F + (i % 2 ? noise(rng) : height(rng))));
  }
  return c;
}

TEST(PlaneInlierCount, TheFloatBoundDecidesAsTheDoubleComparison) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> t(1e-3, 10.0);
  for (int k = 0; k < 2000; ++k) {
    const double threshold = k == 0 ? 0.25 : k == 1 ? 0.3 : t(rng);  // 0.25 is a float, 0.3 is not
    const float bound = float_strict_bound(threshold);
    // The floats next to the threshold decide it.
    float v = static_cast<float>(threshold);
    v = std::nextafter(std::nextafter(v, 0.0F), 0.0F);
    for (int step = 0; step < 5; ++step, v = std::nextafter(v, std::numeric_limits<float>::infinity()))
      EXPECT_EQ(v < bound, static_cast<double>(v) < threshold) << threshold << " " << v;
  }
}

// The order of the sums matters in the last bit: random coefficients and points of mixed
// magnitudes would expose any other order within a few hundred draws.
TEST(PlaneInlierCount, TheDistanceIsEigensDotBitForBit) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0F, 1.0F);
  std::uniform_int_distribution<int> e(-6, 6);
  auto draw = [&] { return std::ldexp(u(rng), e(rng)); };
  int differs_from_left_to_right = 0;
  for (int k = 0; k < 200000; ++k) {
    Eigen::VectorXf coeff(4);
    coeff << draw(), draw(), draw(), draw();
    const Eigen::Vector4f pt(draw(), draw(), draw(), 1.0F);
    const float want = coeff.dot(pt);
    const float got = pcl_plane_distance(coeff[0], coeff[1], coeff[2], coeff[3], pt[0], pt[1], pt[2]);
    ASSERT_EQ(std::memcmp(&want, &got, sizeof want), 0) << k << ": " << want << " vs " << got;
    const float ax = coeff[0] * pt[0], by = coeff[1] * pt[1], cz = coeff[2] * pt[2];
    const float ab = ax + by, abc = ab + cz, lr = abc + coeff[3];
    differs_from_left_to_right += lr != want;
  }
  EXPECT_GT(differs_from_left_to_right, 1000);  // so the draws do tell the orders apart
}

TEST(PlaneInlierCount, CountsAsPclsPlaneModelForEveryHypothesis) {
  const auto cloud = noisy_ground(20011, 3);  // not a multiple of any vector width
  pcl::SampleConsensusModelPlane<pcl::PointXYZ> pcl_model(cloud);
  const ColumnarPlaneModel ours(cloud);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> tilt(-0.2F, 0.2F), offset(-4.0F, -2.0F);
  for (int k = 0; k < 500; ++k) {
    Eigen::Vector3f n(tilt(rng), tilt(rng), 1.0F);
    n.normalize();
    Eigen::VectorXf coeff(4);
    coeff << n[0], n[1], n[2], offset(rng);
    for (const double threshold : {0.3, 0.05, 1.0, 0.7})  // as floats 0.3 rounds up, 0.7 down, 1.0 is exact
      ASSERT_EQ(ours.countWithinDistance(coeff, threshold), pcl_model.countWithinDistance(coeff, threshold))
          << "hypothesis " << k << ", threshold " << threshold;
  }
  Eigen::VectorXf wrong_size(3);
  wrong_size << 0, 0, 1;
  EXPECT_EQ(ours.countWithinDistance(wrong_size, 0.3), 0u);  // PCL's answer to an invalid model
}

TEST(PlaneInlierCount, RansacFindsWhatSacSegmentationFinds) {
  for (const unsigned seed : {1u, 2u, 5u}) {
    const auto cloud = noisy_ground(20000, seed);
    pcl::SACSegmentation<pcl::PointXYZ> seg;
    seg.setOptimizeCoefficients(true);
    seg.setModelType(pcl::SACMODEL_PLANE);
    seg.setMethodType(pcl::SAC_RANSAC);
    seg.setDistanceThreshold(0.3);
    seg.setMaxIterations(2000);
    seg.setInputCloud(cloud);
    pcl::ModelCoefficients want;
    pcl::PointIndices want_inliers;
    seg.segment(want_inliers, want);

    // geometry/ground_plane.cc's steps.
    const auto model = std::make_shared<ColumnarPlaneModel>(cloud);
    pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, 0.3);
    ransac.setMaxIterations(2000);
    ASSERT_TRUE(ransac.computeModel());
    std::vector<int> inliers;
    ransac.getInliers(inliers);
    Eigen::VectorXf found(4), refined(4);
    ransac.getModelCoefficients(found);
    model->optimizeModelCoefficients(inliers, found, refined);
    model->selectWithinDistance(refined, 0.3, inliers);

    ASSERT_EQ(want.values.size(), 4u);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(refined[i], want.values[i]) << "seed " << seed << ", coefficient " << i;
    EXPECT_EQ(inliers, want_inliers.indices) << "seed " << seed;
    EXPECT_GT(inliers.size(), 5000u);
  }
}

}  // namespace
}  // namespace dul
