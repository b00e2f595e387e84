#include "geometry/plane_inlier_count.h"

#include <cmath>
#include <limits>

namespace dul {

float float_strict_bound(double threshold) {
  float f = static_cast<float>(threshold);  // the nearest float, above or below
  if (static_cast<double>(f) < threshold) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

ColumnarPlaneModel::ColumnarPlaneModel(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud)
    : pcl::SampleConsensusModelPlane<pcl::PointXYZ>(cloud, /*random=*/false) {
  x_.reserve(indices_->size());
  y_.reserve(indices_->size());
  z_.reserve(indices_->size());
  for (const auto i : *indices_) {
    x_.push_back((*input_)[i].x);
    y_.push_back((*input_)[i].y);
    z_.push_back((*input_)[i].z);
  }
  columns_of_cloud_ = input_.get();
  columns_of_indices_ = indices_.get();
}

std::size_t ColumnarPlaneModel::countWithinDistance(const Eigen::VectorXf& model_coefficients, double threshold) const {
  // The columns hold the cloud and indices this model was built with; given others, PCL counts.
  if (input_.get() != columns_of_cloud_ || indices_.get() != columns_of_indices_ || x_.size() != indices_->size() ||
      !isModelValid(model_coefficients))
    return pcl::SampleConsensusModelPlane<pcl::PointXYZ>::countWithinDistance(model_coefficients, threshold);
  const float a = model_coefficients[0], b = model_coefficients[1], c = model_coefficients[2],
              d = model_coefficients[3];
  const float bound = float_strict_bound(threshold);
  const float *x = x_.data(), *y = y_.data(), *z = z_.data();
  const std::size_t n = x_.size();
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    count += std::fabs(pcl_plane_distance(a, b, c, d, x[i], y[i], z[i])) < bound ? 1 : 0;
  }
  return count;
}

}  // namespace dul
