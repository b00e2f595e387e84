// PCL's RANSAC plane model with a faster inlier count. RANSAC scores every hypothesis by
// counting the points within the threshold (`countWithinDistance`), and Debian's PCL, built for
// the baseline x86-64 ISA, takes its scalar path there (its SSE path needs SSE4.1): 0.55 s of a
// synthetic place, whose 14% inliers stop RANSAC's 99% test after about 1,700 hypotheses on
// 20,000 points (about 16 ns a point). This model counts from a copy of the points in columns
// (x, y, z each contiguous), a loop the compiler vectorises, with the same float arithmetic as
// PCL's scalar path, so each count, and so the whole RANSAC run (same samples, same random
// numbers), is PCL's own, bit for bit (tests/geometry/plane_inlier_count_test.cc).
#pragma once

#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/sac_model_plane.h>

namespace dul {

// A point's signed distance to the plane a x + b y + c z + d = 0 as PCL's scalar path computes
// it: Eigen's 4-float dot of [a, b, c, d] and [x, y, z, 1], i.e. (a x + c z) + (b y + d).
// No FMA may contract it: plane_inlier_count.cc, which counts with it, is compiled with
// -ffp-contract=off (CMakeLists.txt).
inline float pcl_plane_distance(float a, float b, float c, float d, float x, float y, float z) {
  const float ax = a * x, by = b * y, cz = c * z;
  const float even = ax + cz, odd = by + d;
  return even + odd;
}

class ColumnarPlaneModel : public pcl::SampleConsensusModelPlane<pcl::PointXYZ> {
 public:
  // Every point of `cloud`, as PCL's model over the same cloud (with random = false: the same
  // fixed seed for the samples).
  explicit ColumnarPlaneModel(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud);

  // PCL's count: the points whose |a x + b y + c z + d| (float, PCL's order of operations),
  // widened to double, is below `threshold`.
  std::size_t countWithinDistance(const Eigen::VectorXf& model_coefficients, double threshold) const override;

 private:
  std::vector<float> x_, y_, z_;                                            // the points in indices_ order
  const void *columns_of_cloud_ = nullptr, *columns_of_indices_ = nullptr;  // what they were copied from
};

// The float bound of a double threshold: for every float v, v < float_strict_bound(t) exactly
// when (double)v < t. It is t itself where a float holds t, else the next float above t.
float float_strict_bound(double threshold);

}  // namespace dul
