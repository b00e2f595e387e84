#include "geometry/ground_plane.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <Eigen/Eigenvalues>

#include "core/error.h"
#include "core/runtime/rng.h"
#include "geometry/plane_inlier_count.h"
#include "geometry/robust_stats.h"

namespace dul {

namespace {

Eigen::Vector3d centroid(const PointCloud& c) {
  Eigen::Vector3d s(0, 0, 0);
  for (const auto& p : c.xyz) s += Eigen::Vector3d(p[0], p[1], p[2]);
  return s / std::max<size_t>(1, c.size());
}

// Skewness sign of the projections: > 0 when the long tail lies along +axis.
double skew(const std::vector<double>& h) {
  double m = 0;
  for (double x : h) m += x;
  m /= std::max<size_t>(1, h.size());
  double m2 = 0, m3 = 0;
  for (double x : h) {
    m2 += (x - m) * (x - m);
    m3 += (x - m) * (x - m) * (x - m);
  }
  return m2 > 0 ? m3 / std::pow(m2, 1.5) : 0;
}

Eigen::Vector3d project_to_plane(const Eigen::Vector3d& a, const Eigen::Vector3d& n) { return a - a.dot(n) * n; }

}  // namespace

GroundPlane fit_ground_plane(const PointCloud& cloud, const PlaneFitOptions& o,
                             const std::vector<Eigen::Vector3d>& cameras, const Eigen::Vector3d& first_camera_right) {
  if (cloud.size() < 3) throw Error("ground plane: the cloud has " + std::to_string(cloud.size()) + " points");
  const Eigen::Vector3d c0 = centroid(cloud);

  // A first guess of up: towards the cameras, or the cloud's thinnest axis oriented by skew.
  Eigen::Vector3d up0;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : cloud.xyz) {
    const Eigen::Vector3d d = Eigen::Vector3d(p[0], p[1], p[2]) - c0;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d thin = eig.eigenvectors().col(0);
  std::vector<double> h0(cloud.size());
  auto heights = [&](const Eigen::Vector3d& axis, const Eigen::Vector3d& origin, std::vector<double>& out) {
    for (size_t i = 0; i < cloud.size(); ++i)
      out[i] = (Eigen::Vector3d(cloud.xyz[i][0], cloud.xyz[i][1], cloud.xyz[i][2]) - origin).dot(axis);
  };
  const bool by_cameras = !cameras.empty() && o.up_from == PlaneUp::Cameras;
  if (by_cameras) {
    Eigen::Vector3d cm(0, 0, 0);
    for (const auto& c : cameras) cm += c;
    cm /= static_cast<double>(cameras.size());
    up0 = thin.dot(cm - c0) >= 0 ? thin : -thin;
  } else {
    heights(thin, c0, h0);
    up0 = skew(h0) >= 0 ? thin : -thin;
  }

  // Fit on the lower part of the cloud.
  heights(up0, c0, h0);
  const double cut = quantile(h0, o.lower_fraction);
  pcl::PointCloud<pcl::PointXYZ>::Ptr low(new pcl::PointCloud<pcl::PointXYZ>);
  for (size_t i = 0; i < cloud.size(); ++i)
    if (h0[i] <= cut) low->push_back(pcl::PointXYZ(cloud.xyz[i][0], cloud.xyz[i][1], cloud.xyz[i][2]));
  if (low->size() < 3) throw Error("ground plane: too few points in the lower part of the cloud");

  // RANSAC on a sample of the lower part (one point drawn from each of `sample_points` equal
  // strata of it), then least squares on all of it.
  pcl::PointCloud<pcl::PointXYZ>::Ptr sample = low;
  if (o.sample_points > 0 && low->size() > static_cast<size_t>(o.sample_points)) {
    sample.reset(new pcl::PointCloud<pcl::PointXYZ>);
    Rng rng(0x9a5e);  // fixed: the same cloud gives the same plane
    const size_t m = static_cast<size_t>(o.sample_points);
    sample->reserve(m);
    for (size_t i = 0; i < m; ++i) {
      const size_t lo = i * low->size() / m, hi = (i + 1) * low->size() / m;
      sample->push_back((*low)[lo + static_cast<size_t>(rng.next() % std::max<size_t>(1, hi - lo))]);
    }
  }
  // PCL's RANSAC as pcl::SACSegmentation runs it (plane model, fixed seed, PCL's default
  // probability 0.99, then the coefficients refined on the inliers and the inliers selected
  // again), with the plane model's inlier count in columns (geometry/plane_inlier_count.h).
  const auto model = std::make_shared<ColumnarPlaneModel>(sample);
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, o.distance_threshold_m);
  ransac.setMaxIterations(o.max_iterations);
  pcl::ModelCoefficients coeff;
  pcl::PointIndices sample_inliers;
  if (ransac.computeModel()) {
    ransac.getInliers(sample_inliers.indices);
    Eigen::VectorXf found(4), refined(4);
    ransac.getModelCoefficients(found);
    model->optimizeModelCoefficients(sample_inliers.indices, found, refined);
    coeff.values.assign(refined.data(), refined.data() + refined.size());
    model->selectWithinDistance(refined, o.distance_threshold_m, sample_inliers.indices);
  }

  GroundPlane g;
  g.fitted = low->size();
  if (coeff.values.size() != 4 || sample_inliers.indices.size() < 3) {
    g.inliers = 0;
    g.holds = false;
    return g;
  }
  Eigen::Vector3d n(coeff.values[0], coeff.values[1], coeff.values[2]);
  double offset = coeff.values[3] / n.norm();
  n.normalize();
  // Refine on all the lower points: the inliers of the current plane, then the least-squares
  // plane through them (their centroid and smallest principal axis), twice.
  std::vector<int> inliers;
  Eigen::Vector3d origin(0, 0, 0);
  auto point = [&](int i) { return Eigen::Vector3d((*low)[i].x, (*low)[i].y, (*low)[i].z); };
  for (int round = 0; round < 2; ++round) {
    inliers.clear();
    for (int i = 0; i < static_cast<int>(low->size()); ++i)
      if (std::abs(point(i).dot(n) + offset) <= o.distance_threshold_m) inliers.push_back(i);
    if (inliers.size() < 3) break;
    origin.setZero();
    for (int i : inliers) origin += point(i);
    origin /= static_cast<double>(inliers.size());
    Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
    for (int i : inliers) {
      const Eigen::Vector3d d = point(i) - origin;
      c += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> e(c);
    const Eigen::Vector3d refined = e.eigenvectors().col(0);
    n = refined.dot(n) >= 0 ? refined : -refined;
    offset = -n.dot(origin);
  }
  g.inliers = inliers.size();
  if (inliers.size() < 3) {
    g.holds = false;
    return g;
  }
  double se = 0;
  for (int i : inliers) {
    const double d = (point(i) - origin).dot(n);
    se += d * d;
  }
  g.rmse = std::sqrt(se / static_cast<double>(inliers.size()));

  // Upward orientation: cameras lie above the ground; without them (or by up_from: heights) the
  // cloud's mass does.
  bool down;
  if (by_cameras) {
    double above = 0;
    for (const auto& c : cameras) above += (c - origin).dot(n);
    down = above < 0;
  } else {
    std::vector<double> h(cloud.size());
    heights(n, origin, h);
    down = quantile(h, 0.95) < -quantile(h, 0.05);
  }
  if (down) n = -n;
  g.flipped = down;
  g.normal = n;
  g.origin = origin;

  Eigen::Vector3d u;
  switch (o.axes) {
    case PlaneAxes::WorldX:
      u = project_to_plane(Eigen::Vector3d(1, 0, 0), n);
      break;
    case PlaneAxes::FirstCamera:
      u = project_to_plane(first_camera_right, n);
      break;
    case PlaneAxes::Pca: {
      Eigen::Matrix2d c2 = Eigen::Matrix2d::Zero();
      const Eigen::Vector3d a = project_to_plane(Eigen::Vector3d(1, 0, 0), n).normalized(), b = n.cross(a);
      for (int idx : inliers) {
        const Eigen::Vector3d d = point(idx) - origin;
        const Eigen::Vector2d q(d.dot(a), d.dot(b));
        c2 += q * q.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> e2(c2);
      const Eigen::Vector2d major = e2.eigenvectors().col(1);
      u = major[0] * a + major[1] * b;
      break;
    }
  }
  if (u.norm() < 1e-6) u = project_to_plane(Eigen::Vector3d(0, 1, 0), n);
  g.u = u.normalized();
  g.v = n.cross(g.u);
  g.holds = static_cast<double>(g.inliers) >= o.min_inlier_fraction * static_cast<double>(g.fitted);
  return g;
}

}  // namespace dul
