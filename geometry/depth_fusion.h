// Depth fusion: a dense coloured cloud from registered views and their depth maps, when
// COLMAP's dense stereo is unavailable (no CUDA). Each view's depth prior is aligned to the
// sparse SfM points it observes by a robust scale-and-shift fit (RANSAC on two-point samples,
// then least squares on the inliers), back-projected with the view's pose, and kept only where
// other views agree on the depth. Metric depth (the synthetic world's) skips the fit.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/config/fields.h"
#include "core/formats/colmap_model.h"
#include "core/formats/ply.h"

namespace dul {

enum class PriorSpace { Depth, InverseDepth };
inline const EnumTable<PriorSpace>& enum_table(PriorSpace) {
  static const EnumTable<PriorSpace> t = {{"depth", PriorSpace::Depth}, {"inverse_depth", PriorSpace::InverseDepth}};
  return t;
}

struct DepthFusionOptions {
  PriorSpace prior_space = PriorSpace::InverseDepth;  // relative-depth models predict disparity
  int stride = 0;                                     // back-project every stride-th pixel; 0: about 256 px per side
  double consistency = 0.05;                          // relative depth disagreement tolerated between views
  int min_consistent = 1;                             // other views that must agree (0: no check)
  int neighbors = 4;                                  // views checked against, nearest camera centres first
  double ransac_threshold = 0.08;                     // relative residual of an inlier in the scale-shift fit
  int ransac_iterations = 300;
  int min_sparse_points = 8;  // fewer SfM observations: the view is not fused
  template <class V>
  void visit(V& v) {
    v("prior_space", prior_space, "depth: the prior is affine in depth; inverse_depth: affine in disparity");
    v("stride", stride, "back-project every stride-th pixel in each direction; 0: about 256 samples per image side");
    v("consistency", consistency, "relative depth tolerance of the multi-view consistency check");
    v("min_consistent", min_consistent, "other views that must agree on a point (0 disables the check)");
    v("neighbors", neighbors, "views a point is checked against (nearest cameras)");
    v("ransac_threshold", ransac_threshold, "relative residual of an inlier in the scale-and-shift fit");
    v("ransac_iterations", ransac_iterations, "RANSAC iterations of the scale-and-shift fit");
    v("min_sparse_points", min_sparse_points, "views observing fewer SfM points are not fused");
  }
  void validate() const {
    require(stride >= 0, "stride", "must be >= 0 (0: about 256 samples per side), got {}", stride);
    require(min_consistent >= 0, "min_consistent", "must be >= 0 (0: no check), got {}", min_consistent);
    require(neighbors >= 1, "neighbors", "must be >= 1, got {}", neighbors);
    require(ransac_iterations >= 1, "ransac_iterations", "must be >= 1, got {}", ransac_iterations);
    require(min_sparse_points >= 0, "min_sparse_points", "must be >= 0, got {}", min_sparse_points);
    require(consistency > 0, "consistency", "must be > 0");
    require(ransac_threshold > 0, "ransac_threshold", "must be > 0");
  }
};

struct ScaleShift {
  double scale = 1, shift = 0;
  int inliers = 0, samples = 0;
  double rmse = 0;  // relative, on the inliers
  bool ok = false;
};

// Fits target ~ scale * prior + shift robustly.
ScaleShift fit_scale_shift(const std::vector<double>& prior, const std::vector<double>& target,
                           const DepthFusionOptions& o, uint64_t seed);

struct FusionView {
  colmap::Camera camera;
  colmap::Image pose;
  cv::Mat image;        // BGR 8-bit, the camera's size
  cv::Mat prior;        // CV_32F depth prior, any size (resampled to the image); 0 = invalid
  bool metric = false;  // prior already holds depth in scene units
};

struct FusionReport {
  int views = 0, fused_views = 0;
  std::vector<ScaleShift> fits;  // per view
  int64_t candidates = 0, kept = 0;
};

// A dense depth map from a view's sparse SfM observations alone (pull-push interpolation over a
// pyramid, filling gaps up to `max_gap_px`), for when COLMAP has no dense stereo and no depth
// prior is given. In the model's units; 0 where no observation is near.
cv::Mat densify_sparse_depth(const colmap::Camera& cam, const colmap::Image& pose, const colmap::Model& model,
                             int max_gap_px);

// `model` supplies the sparse points the priors are aligned to (unused for metric views).
PointCloud fuse_depths(const std::vector<FusionView>& views, const colmap::Model& model, const DepthFusionOptions& o,
                       FusionReport* report = nullptr);

}  // namespace dul
