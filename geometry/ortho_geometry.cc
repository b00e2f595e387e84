#include "geometry/ortho_geometry.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <Eigen/Dense>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/io/image_io.h"
#include "core/runtime/log.h"
#include "geometry/robust_stats.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

void add_cameras(const colmap::Model& m, OrthoGeometry& g) {
  bool first = true;
  for (const auto& [id, im] : m.images) {
    const auto R = im.rotation();
    const auto C = im.center();
    g.centers.emplace_back(C[0], C[1], C[2]);
    g.forwards.emplace_back(R[6], R[7], R[8]);
    g.names.push_back(fs::path(im.name).filename().string());
    if (first) g.first_right = Eigen::Vector3d(R[0], R[1], R[2]);
    first = false;
  }
}

cv::Mat read_depth(const std::string& path, double scale_m) {
  const cv::Mat png = read_image(path, cv::IMREAD_UNCHANGED);
  if (png.channels() != 1) throw FormatError(path + ": a depth map must have one channel");
  cv::Mat f;
  png.convertTo(f, CV_32F, scale_m > 0 ? scale_m : (png.depth() == CV_16U ? 1.0 / 65535.0 : 1.0 / 255.0));
  return f;
}

// The prior's space from its sidecar (<stem>.json beside <stem>.png), when it says.
bool sidecar_says_depth(const std::string& depth_png, PriorSpace fallback) {
  fs::path side = fs::path(depth_png).replace_extension(".json");
  if (!fs::exists(side)) return fallback == PriorSpace::Depth;
  std::ifstream in(side);
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception&) {
    return fallback == PriorSpace::Depth;
  }
  return j.value("space", fallback == PriorSpace::Depth ? "depth" : "inverse_depth") == "depth";
}

std::vector<FusionView> fusion_views(const RenderInput& in, const colmap::Model& model, bool metric) {
  std::map<std::string, const colmap::Image*> by_name;
  for (const auto& [id, im] : model.images) by_name[fs::path(im.name).filename().string()] = &im;
  std::vector<FusionView> views;
  for (size_t k = 0; k < in.images.size(); ++k) {
    if (k >= in.depth_maps.size() || in.depth_maps[k].empty() || !fs::exists(in.depth_maps[k])) continue;
    auto it = by_name.find(fs::path(in.images[k]).filename().string());
    if (it == by_name.end()) continue;  // not registered
    FusionView v;
    v.pose = *it->second;
    v.camera = model.cameras.at(v.pose.camera_id);
    v.image = read_image(in.images[k], cv::IMREAD_COLOR);
    if (v.image.cols != static_cast<int>(v.camera.width) || v.image.rows != static_cast<int>(v.camera.height))
      cv::resize(v.image, v.image, cv::Size(static_cast<int>(v.camera.width), static_cast<int>(v.camera.height)));
    v.prior = read_depth(in.depth_maps[k], metric ? in.depth_png_scale_m : 0);
    v.metric = metric;
    views.push_back(std::move(v));
  }
  return views;
}

PointCloud sparse_cloud(const colmap::Model& m) {
  PointCloud c;
  for (const auto& [id, p] : m.points)
    c.add(static_cast<float>(p.xyz[0]), static_cast<float>(p.xyz[1]), static_cast<float>(p.xyz[2]), p.rgb[0], p.rgb[1],
          p.rgb[2]);
  return c;
}

// No dense stereo and no depth priors: interpolate each view's sparse depths, and let the
// multi-view consistency check keep what several views agree on.
PointCloud densified_cloud(const RenderInput& in, const colmap::Model& model, const OrthoOptions& o,
                           FusionReport* rep) {
  std::vector<FusionView> dense;
  std::map<std::string, size_t> index;
  for (size_t k = 0; k < in.images.size(); ++k) index[fs::path(in.images[k]).filename().string()] = k;
  for (const auto& [id, im] : model.images) {
    auto it = index.find(fs::path(im.name).filename().string());
    if (it == index.end()) continue;
    FusionView v;
    v.pose = im;
    v.camera = model.cameras.at(im.camera_id);
    v.image = read_image(in.images[it->second], cv::IMREAD_COLOR);
    if (v.image.cols != static_cast<int>(v.camera.width) || v.image.rows != static_cast<int>(v.camera.height))
      cv::resize(v.image, v.image, cv::Size(static_cast<int>(v.camera.width), static_cast<int>(v.camera.height)));
    v.prior = densify_sparse_depth(v.camera, v.pose, model, o.densify_max_gap_px);
    v.metric = true;  // already in the model's units
    dense.push_back(std::move(v));
  }
  DepthFusionOptions fo = o.fusion;
  if (fo.stride == 0) fo.stride = 2;  // interpolated depth is blocky: every other pixel is plenty
  return fuse_depths(dense, model, fo, rep);
}

nlohmann::json fusion_json(const FusionReport& r) {
  nlohmann::json j;
  j["views"] = r.views;
  j["fused_views"] = r.fused_views;
  j["candidates"] = r.candidates;
  j["kept"] = r.kept;
  auto& fits = j["fits"];
  fits = nlohmann::json::array();
  for (const auto& f : r.fits)
    fits.push_back(
        {{"scale", f.scale}, {"shift", f.shift}, {"inliers", f.inliers}, {"samples", f.samples}, {"ok", f.ok}});
  return j;
}

// The depth maps fused over `model`'s cameras. Relative priors say in their sidecar whether they
// hold depth or inverse depth; metric ones are depth.
PointCloud fused_cloud(const RenderInput& in, const std::vector<FusionView>& views, const colmap::Model& model,
                       const OrthoOptions& o, bool metric, nlohmann::json& info) {
  FusionReport rep;
  DepthFusionOptions fo = o.fusion;
  if (!metric && !in.depth_maps.empty() && !in.depth_maps[0].empty())
    fo.prior_space =
        sidecar_says_depth(in.depth_maps[0], fo.prior_space) ? PriorSpace::Depth : PriorSpace::InverseDepth;
  PointCloud cloud = fuse_depths(views, model, fo, &rep);
  info = fusion_json(rep);
  return cloud;
}

}  // namespace

OrthoGeometry ortho_geometry(const RenderInput& in, const OrthoOptions& o, nlohmann::json& timings,
                             nlohmann::json& fusion_info, std::string& failure) {
  OrthoGeometry g;
  if (!in.cloud_path.empty()) {
    g.cloud = read_ply(in.cloud_path);
    g.metric = o.cloud_is_metric;
    g.source = "cloud";
    if (!in.poses_dir.empty()) {
      g.poses = colmap::read_model(in.poses_dir);
      add_cameras(g.poses, g);
    }
  } else if (!in.poses_dir.empty()) {
    g.known = colmap::read_model(in.poses_dir);
    g.has_known = true;
    g.poses = g.known;
    add_cameras(g.known, g);
    const bool depth_scaled = in.depth_png_scale_m > 0;
    g.metric = depth_scaled && !in.depth_in_model_units;
    auto views = fusion_views(in, g.known, depth_scaled);
    if (!views.empty()) {
      g.cloud = fused_cloud(in, views, g.known, o, depth_scaled, fusion_info);
      g.source = g.metric ? "known_poses+depth_fusion" : "reconstruction+depth_fusion";
    } else {
      if (o.densify_sparse && !g.known.points.empty()) {
        FusionReport rep;
        g.cloud = densified_cloud(in, g.known, o, &rep);
        fusion_info = fusion_json(rep);
        g.source = "known_poses+sparse+densified";
      }
      if (g.cloud.size() < static_cast<size_t>(o.min_cloud_points)) {
        g.cloud = sparse_cloud(g.known);
        g.source = "known_poses+sparse";
      }
    }
  } else {
    const std::string work = in.work_dir.empty() ? (fs::temp_directory_path() / "dul-render").string() : in.work_dir;
    const ColmapResult cr = run_colmap(in.images, work + "/colmap", o.colmap);
    timings["colmap"] = cr.seconds;
    // Where COLMAP's time went: features, matching, verification, mapper, dense.
    for (const auto& [part, seconds] : cr.step_seconds) timings["colmap_" + part] = seconds;
    g.source = "colmap";
    g.colmap_info = {{"views", in.images.size()},
                     {"registered", cr.registered},
                     {"mapper_runs", cr.mapper_runs},
                     {"mapper_seed", cr.mapper_seed},
                     {"matching", cr.matching}};
    if (!cr.scene_groups.empty()) g.colmap_info["scene_groups"] = cr.scene_groups;
    if (!cr.ok) {
      failure = "reconstruction failed: " + cr.reason;
      return g;
    }
    add_cameras(cr.model, g);
    g.poses = cr.model;
    if (!cr.fused_ply.empty()) {
      g.cloud = read_ply(cr.fused_ply);
      g.source = "colmap_dense";
    } else {
      auto views = fusion_views(in, cr.model, false);
      if (!views.empty()) {
        g.cloud = fused_cloud(in, views, cr.model, o, false, fusion_info);
        g.source = "colmap+depth_fusion";
      }
      if (g.cloud.size() < static_cast<size_t>(o.min_cloud_points) && o.densify_sparse) {
        FusionReport rep;
        g.cloud = densified_cloud(in, cr.model, o, &rep);
        fusion_info = fusion_json(rep);
        g.source = "colmap_sparse+densified";
      }
      if (g.cloud.size() < static_cast<size_t>(o.min_cloud_points)) {
        g.cloud = sparse_cloud(cr.model);
        g.source = "colmap_sparse";
      }
    }
  }
  return g;
}

}  // namespace dul
