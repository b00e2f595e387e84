#include "geometry/depth_fusion.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "core/runtime/rng.h"

namespace dul {

ScaleShift fit_scale_shift(const std::vector<double>& x, const std::vector<double>& y, const DepthFusionOptions& o,
                           uint64_t seed) {
  ScaleShift best;
  best.samples = static_cast<int>(x.size());
  if (x.size() < 2) return best;
  Rng rng(seed);
  auto inliers_of = [&](double s, double t, std::vector<size_t>* idx) {
    int count = 0;
    for (size_t i = 0; i < x.size(); ++i) {
      const double pred = s * x[i] + t;
      if (std::abs(pred - y[i]) <= o.ransac_threshold * std::abs(y[i])) {
        ++count;
        if (idx) idx->push_back(i);
      }
    }
    return count;
  };
  double bs = 1, bt = 0;
  int bn = -1;
  for (int it = 0; it < o.ransac_iterations; ++it) {
    const size_t a = rng.next() % x.size(), b = rng.next() % x.size();
    if (a == b || std::abs(x[a] - x[b]) < 1e-12) continue;
    const double s = (y[a] - y[b]) / (x[a] - x[b]), t = y[a] - s * x[a];
    if (!(s > 0)) continue;  // depth grows with the prior in the chosen space
    const int n = inliers_of(s, t, nullptr);
    if (n > bn) {
      bn = n;
      bs = s;
      bt = t;
    }
  }
  if (bn < 2) return best;
  // Least squares on the inliers with relative residuals (weights 1/y), re-selecting the inliers
  // with a tightening threshold, so outliers that happen to lie near the line drop out.
  double s = bs, t = bt, thr = o.ransac_threshold;
  std::vector<size_t> idx;
  for (int round = 0; round < 3; ++round, thr *= 0.5) {
    idx.clear();
    for (size_t i = 0; i < x.size(); ++i)
      if (std::abs(s * x[i] + t - y[i]) <= thr * std::abs(y[i])) idx.push_back(i);
    if (idx.size() < 2) break;
    Eigen::MatrixXd A(idx.size(), 2);
    Eigen::VectorXd b(idx.size());
    for (size_t k = 0; k < idx.size(); ++k) {
      const double w = 1.0 / std::max(1e-9, std::abs(y[idx[k]]));
      A(static_cast<long>(k), 0) = x[idx[k]] * w;
      A(static_cast<long>(k), 1) = w;
      b(static_cast<long>(k)) = y[idx[k]] * w;
    }
    const Eigen::Vector2d st = A.colPivHouseholderQr().solve(b);
    s = st[0];
    t = st[1];
  }
  best.scale = s;
  best.shift = t;
  idx.clear();
  best.inliers = inliers_of(best.scale, best.shift, &idx);
  double se = 0;
  for (size_t i : idx) {
    const double r = (best.scale * x[i] + best.shift - y[i]) / y[i];
    se += r * r;
  }
  best.rmse = idx.empty() ? 0 : std::sqrt(se / idx.size());
  best.ok = best.scale > 0 && best.inliers >= 2;
  return best;
}

namespace {

struct ViewGeom {
  Eigen::Matrix3d R;
  Eigen::Vector3d t, C;
  double fx, fy, cx, cy;
  int w, h;
  cv::Mat depth;  // CV_32F at image size, scene units, 0 invalid
};

ViewGeom geometry_of(const FusionView& v) {
  ViewGeom g;
  const auto r = v.pose.rotation();
  g.R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  g.t = Eigen::Vector3d(v.pose.t[0], v.pose.t[1], v.pose.t[2]);
  g.C = -g.R.transpose() * g.t;
  g.fx = v.camera.fx();
  g.fy = v.camera.fy();
  g.cx = v.camera.cx();
  g.cy = v.camera.cy();
  g.w = static_cast<int>(v.camera.width);
  g.h = static_cast<int>(v.camera.height);
  return g;
}

}  // namespace

cv::Mat densify_sparse_depth(const colmap::Camera& cam, const colmap::Image& pose, const colmap::Model& model,
                             int max_gap_px) {
  const int w = static_cast<int>(cam.width), h = static_cast<int>(cam.height);
  const ViewGeom g = geometry_of(FusionView{cam, pose, cv::Mat(), cv::Mat(), false});
  cv::Mat sum(h, w, CV_32F, cv::Scalar(0)), wt(h, w, CV_32F, cv::Scalar(0));
  for (const auto& p2 : pose.points2d) {
    if (p2.point3d_id < 0) continue;
    auto it = model.points.find(static_cast<uint64_t>(p2.point3d_id));
    if (it == model.points.end()) continue;
    const Eigen::Vector3d X(it->second.xyz[0], it->second.xyz[1], it->second.xyz[2]);
    const double z = (g.R * X + g.t)[2];
    const int u = static_cast<int>(p2.x), v = static_cast<int>(p2.y);
    if (z <= 0 || u < 0 || v < 0 || u >= w || v >= h) continue;
    sum.at<float>(v, u) += static_cast<float>(z);
    wt.at<float>(v, u) += 1;
  }
  // Pull: 2x2 sums up to the largest gap; push: fill empty pixels from their parents.
  std::vector<cv::Mat> S{sum}, W{wt};
  for (int cell = 1; cell < max_gap_px && S.back().rows > 1 && S.back().cols > 1; cell *= 2) {
    cv::Mat s2, w2;
    cv::resize(S.back(), s2, cv::Size((S.back().cols + 1) / 2, (S.back().rows + 1) / 2), 0, 0, cv::INTER_AREA);
    cv::resize(W.back(), w2, s2.size(), 0, 0, cv::INTER_AREA);
    S.push_back(s2);
    W.push_back(w2);
  }
  for (size_t l = S.size() - 1; l > 0; --l) {
    cv::Mat& fs = S[l - 1];
    cv::Mat& fw = W[l - 1];
    for (int r = 0; r < fs.rows; ++r)
      for (int c = 0; c < fs.cols; ++c)
        if (fw.at<float>(r, c) <= 0) {
          const int pr = std::min(r / 2, S[l].rows - 1), pc = std::min(c / 2, S[l].cols - 1);
          const float pw = W[l].at<float>(pr, pc);
          if (pw > 0) {
            fs.at<float>(r, c) = S[l].at<float>(pr, pc) / pw;
            fw.at<float>(r, c) = 1;
          }
        }
  }
  cv::Mat depth(h, w, CV_32F, cv::Scalar(0));
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const float ww = W[0].at<float>(r, c);
      if (ww > 0) depth.at<float>(r, c) = S[0].at<float>(r, c) / ww;
    }
  return depth;
}

PointCloud fuse_depths(const std::vector<FusionView>& views, const colmap::Model& model, const DepthFusionOptions& o,
                       FusionReport* report) {
  FusionReport rep;
  rep.views = static_cast<int>(views.size());
  std::vector<ViewGeom> geo;
  std::map<std::string, size_t> by_name;
  for (size_t k = 0; k < views.size(); ++k) {
    geo.push_back(geometry_of(views[k]));
    by_name[views[k].pose.name] = k;
  }
  // Align each prior and turn it into depth at the image's size.
  for (size_t k = 0; k < views.size(); ++k) {
    const FusionView& v = views[k];
    ViewGeom& g = geo[k];
    cv::Mat prior;
    if (v.prior.cols != g.w || v.prior.rows != g.h)
      cv::resize(v.prior, prior, cv::Size(g.w, g.h), 0, 0, cv::INTER_NEAREST);
    else
      prior = v.prior;
    ScaleShift fit;
    if (v.metric) {
      fit.ok = true;
    } else {
      std::vector<double> x, y;
      for (const auto& p2 : v.pose.points2d) {
        if (p2.point3d_id < 0) continue;
        auto it = model.points.find(static_cast<uint64_t>(p2.point3d_id));
        if (it == model.points.end()) continue;
        const Eigen::Vector3d X(it->second.xyz[0], it->second.xyz[1], it->second.xyz[2]);
        const double z = (g.R * X + g.t)[2];
        const int u = static_cast<int>(p2.x), vv = static_cast<int>(p2.y);
        if (z <= 0 || u < 0 || vv < 0 || u >= g.w || vv >= g.h) continue;
        const float d = prior.at<float>(vv, u);
        if (d <= 0) continue;
        x.push_back(d);
        y.push_back(o.prior_space == PriorSpace::Depth ? z : 1.0 / z);
      }
      if (static_cast<int>(x.size()) >= o.min_sparse_points) fit = fit_scale_shift(x, y, o, 1000 + k);
      fit.samples = static_cast<int>(x.size());
    }
    rep.fits.push_back(fit);
    g.depth = cv::Mat(g.h, g.w, CV_32F, cv::Scalar(0));
    if (!fit.ok) continue;
    for (int r = 0; r < g.h; ++r)
      for (int c = 0; c < g.w; ++c) {
        const float d = prior.at<float>(r, c);
        if (d <= 0) continue;
        double z = v.metric ? d : fit.scale * d + fit.shift;
        if (!v.metric && o.prior_space == PriorSpace::InverseDepth) z = z > 1e-9 ? 1.0 / z : 0;
        g.depth.at<float>(r, c) = static_cast<float>(z > 0 ? z : 0);
      }
    rep.fused_views += 1;
  }

  // Back-project, keeping points that enough neighbouring views agree with.
  PointCloud cloud;
  for (size_t k = 0; k < views.size(); ++k) {
    const ViewGeom& g = geo[k];
    if (!rep.fits[k].ok) continue;
    std::vector<std::pair<double, size_t>> near;
    for (size_t j = 0; j < views.size(); ++j)
      if (j != k && rep.fits[j].ok) near.emplace_back((geo[j].C - g.C).norm(), j);
    std::sort(near.begin(), near.end());
    if (static_cast<int>(near.size()) > o.neighbors) near.resize(static_cast<size_t>(o.neighbors));
    const int need = std::min<int>(o.min_consistent, static_cast<int>(near.size()));
    const int stride = o.stride > 0 ? o.stride : std::max(1, std::min(g.w, g.h) / 256);
    for (int r = 0; r < g.h; r += stride)
      for (int c = 0; c < g.w; c += stride) {
        const double z = g.depth.at<float>(r, c);
        if (z <= 0) continue;
        ++rep.candidates;
        const Eigen::Vector3d xc((c + 0.5 - g.cx) / g.fx * z, (r + 0.5 - g.cy) / g.fy * z, z);
        const Eigen::Vector3d X = g.R.transpose() * (xc - g.t);
        int agree = 0;
        for (const auto& [dist, j] : near) {
          if (agree >= need) break;
          const ViewGeom& q = geo[j];
          const Eigen::Vector3d p = q.R * X + q.t;
          if (p[2] <= 0) continue;
          const int u = static_cast<int>(std::floor(q.fx * p[0] / p[2] + q.cx));
          const int v = static_cast<int>(std::floor(q.fy * p[1] / p[2] + q.cy));
          if (u < 0 || v < 0 || u >= q.w || v >= q.h) continue;
          const double zq = q.depth.at<float>(v, u);
          if (zq > 0 && std::abs(zq - p[2]) <= o.consistency * zq) ++agree;
        }
        if (agree < need) continue;
        const cv::Vec3b bgr = views[k].image.at<cv::Vec3b>(r, c);
        cloud.add(static_cast<float>(X[0]), static_cast<float>(X[1]), static_cast<float>(X[2]), bgr[2], bgr[1], bgr[0]);
        ++rep.kept;
      }
  }
  if (report) *report = rep;
  return cloud;
}

}  // namespace dul
