#include "geometry/ground_fill.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include <Eigen/Dense>
#include <opencv2/imgcodecs.hpp>

#include "core/io/image_io.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

struct FillView {
  Eigen::Matrix3d R;
  Eigen::Vector3d t, C;
  double fx, fy, cx, cy;  // in the image's own pixels (its size may differ from the camera's)
  cv::Mat image;
};

// Bilinear BGR sample at (x, y), inside the image by construction.
cv::Vec3b sample(const cv::Mat& img, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double ax = x - x0, ay = y - y0;
  const int x1 = std::min(x0 + 1, img.cols - 1), y1 = std::min(y0 + 1, img.rows - 1);
  cv::Vec3b out;
  for (int c = 0; c < 3; ++c) {
    const double top = (1 - ax) * img.at<cv::Vec3b>(y0, x0)[c] + ax * img.at<cv::Vec3b>(y0, x1)[c];
    const double bottom = (1 - ax) * img.at<cv::Vec3b>(y1, x0)[c] + ax * img.at<cv::Vec3b>(y1, x1)[c];
    out[c] = cv::saturate_cast<uint8_t>((1 - ay) * top + ay * bottom);
  }
  return out;
}

}  // namespace

GroundFillReport fill_holes_from_ground_plane(cv::Mat& image, cv::Mat& holes, const OrthoGrid& grid,
                                              const GroundPlane& plane, double pre, double post,
                                              const colmap::Model& poses, const std::vector<std::string>& images,
                                              double min_elevation_deg) {
  GroundFillReport rep;
  std::map<std::string, std::string> path_of;
  for (const auto& p : images) path_of[fs::path(p).filename().string()] = p;
  std::vector<FillView> views;
  for (const auto& [id, im] : poses.images) {
    auto it = path_of.find(fs::path(im.name).filename().string());
    auto cam = poses.cameras.find(im.camera_id);
    if (it == path_of.end() || cam == poses.cameras.end() || cam->second.width == 0) continue;
    FillView v;
    v.image = read_image(it->second, cv::IMREAD_COLOR);
    const auto r = im.rotation();
    v.R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    v.t = Eigen::Vector3d(im.t[0], im.t[1], im.t[2]);
    v.C = -v.R.transpose() * v.t;
    const double sx = static_cast<double>(v.image.cols) / static_cast<double>(cam->second.width);
    const double sy = static_cast<double>(v.image.rows) / static_cast<double>(cam->second.height);
    v.fx = cam->second.fx() * sx, v.fy = cam->second.fy() * sy;
    v.cx = cam->second.cx() * sx, v.cy = cam->second.cy() * sy;
    views.push_back(std::move(v));
  }
  const double min_sin = std::sin(min_elevation_deg * M_PI / 180);
  std::vector<int64_t> used(views.size(), 0);
  for (int y = 0; y < holes.rows; ++y)
    for (int x = 0; x < holes.cols; ++x) {
      if (!holes.at<uint8_t>(y, x)) continue;
      const double u = grid.u_min() + (x + 0.5) * grid.res_m, v = grid.v_max() - (y + 0.5) * grid.res_m;
      const Eigen::Vector3d P = plane.from_plane(u / post, v / post, 0) / pre;  // in the model's units
      int best = -1;
      double best_sin = min_sin, bx = 0, by = 0;
      for (size_t k = 0; k < views.size(); ++k) {
        const FillView& w = views[k];
        const Eigen::Vector3d ray = w.C - P;
        const double s = ray.dot(plane.normal) / ray.norm();
        if (s < best_sin) continue;
        const Eigen::Vector3d c = w.R * P + w.t;
        if (c[2] <= 0) continue;
        const double px = w.fx * c[0] / c[2] + w.cx - 0.5, py = w.fy * c[1] / c[2] + w.cy - 0.5;  // pixel centres at .5
        if (px < 0 || py < 0 || px > w.image.cols - 1 || py > w.image.rows - 1) continue;
        best = static_cast<int>(k), best_sin = s, bx = px, by = py;
      }
      if (best < 0) {
        ++rep.holes_left;
        continue;
      }
      image.at<cv::Vec3b>(y, x) = sample(views[static_cast<size_t>(best)].image, bx, by);
      holes.at<uint8_t>(y, x) = 0;
      ++used[static_cast<size_t>(best)];
      ++rep.filled;
    }
  for (int64_t n : used) rep.views += n > 0;
  return rep;
}

}  // namespace dul
