#include "geometry/ortho_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>

#include <Eigen/Dense>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/io/bounded_read.h"
#include "core/io/image_io.h"
#include "core/runtime/log.h"
#include "core/runtime/stopwatch.h"
#include "geometry/ground_fill.h"
#include "geometry/ortho_geometry.h"
#include "geometry/robust_stats.h"

namespace fs = std::filesystem;

namespace dul {

namespace {

// Harmonisation references are loaded once per path (a folder of satellites is costly to scan).
const ColorStats& reference_stats(const std::string& path) {
  static std::mutex mu;
  static std::map<std::string, ColorStats> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(path);
  if (it == cache.end()) it = cache.emplace(path, load_reference_stats(path)).first;
  return it->second;
}

cv::Mat finish(const cv::Mat& raw, const cv::Mat& holes, const FinishOptions& o, nlohmann::json& side) {
  cv::Mat img = inpaint_holes(raw, holes, o);
  if (o.harmonize != HarmonizeMethod::None && !o.reference.empty()) {
    img = harmonize(img, reference_stats(o.reference), o.harmonize, o.strength);
    side["harmonized"] = true;
  } else {
    side["harmonized"] = false;
  }
  img = center_crop(img, o.crop_fraction);
  side["crop_fraction"] = o.crop_fraction;
  return resize_to(img, o.output_size);
}

// Least-squares meeting point of the cameras' optical axes: where an orbit flight looks.
Eigen::Vector3d look_at(const std::vector<Eigen::Vector3d>& c, const std::vector<Eigen::Vector3d>& f) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < c.size(); ++k) {
    const Eigen::Vector3d d = f[k].normalized();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * c[k];
  }
  return A.colPivHouseholderQr().solve(b);
}

// The recorded yaw of each registered view with a flight log, against its forward direction in
// the plane: the circular mean of the differences turns the plane's axes (u east, v north).
nlohmann::json turn_to_flight_log(GroundPlane& plane, const RenderInput& in, const colmap::Model& poses) {
  std::map<std::string, std::string> path_of;
  for (const auto& img : in.images) path_of[fs::path(img).filename().string()] = img;
  double sx = 0, sy = 0;
  int n = 0;
  for (const auto& [id, im] : poses.images) {
    auto it = path_of.find(fs::path(im.name).filename().string());
    if (it == path_of.end()) continue;
    const fs::path log = fs::path(it->second).replace_extension(".json");
    if (!fs::exists(log)) continue;
    nlohmann::json j;
    try {
      std::ifstream(log) >> j;
    } catch (const nlohmann::json::exception& e) {
      throw FormatError(log.string() + ": not a flight log (" + e.what() + ")");
    }
    if (!j.contains("yaw_deg") || !j["yaw_deg"].is_number()) continue;
    const auto R = im.rotation();
    const Eigen::Vector3d f(R[6], R[7], R[8]);
    const double in_plane = std::atan2(f.dot(plane.v), f.dot(plane.u));
    const double d = j["yaw_deg"].get<double>() * M_PI / 180 - in_plane;
    sx += std::cos(d);
    sy += std::sin(d);
    ++n;
  }
  if (n < 2) return {{"source", "model axes"}, {"logged_views", n}};
  const double delta = std::atan2(sy, sx);
  const Eigen::Vector3d u = std::cos(delta) * plane.u - std::sin(delta) * plane.v;
  const Eigen::Vector3d v = std::sin(delta) * plane.u + std::cos(delta) * plane.v;
  plane.u = u;
  plane.v = v;
  return {{"source", "flight log"},
          {"logged_views", n},
          {"turn_deg", delta * 180 / M_PI},
          {"agreement", std::hypot(sx, sy) / n}};
}

// Every listed image is a readable file: one that is missing or is a folder is an error naming
// it before any stage runs, not a view the known poses or COLMAP quietly leave out. (A place
// rendered from a given cloud may list none.)
void check_images(const RenderInput& in) {
  for (const std::string& image : in.images) {
    std::error_code ec;
    if (!fs::exists(image, ec)) throw Error(image + ": the UAV image does not exist");
    check_regular_file(image, std::numeric_limits<uint64_t>::max(), "UAV image");
  }
}

}  // namespace

namespace {

// The fallback; `known` poses (when given) supply each view's pitch, altitude and yaw.
RenderResult perspective_impl(const RenderInput& in, const FallbackOptions& fb, const FinishOptions& fin,
                              const std::string& reason, const colmap::Model* known, bool per_image = false) {
  const auto t0 = SteadyClock::now();
  if (in.images.empty()) throw Error("render: no images");
  std::map<std::string, std::pair<const colmap::Camera*, const colmap::Image*>> poses;
  if (known)
    for (const auto& [id, im] : known->images)
      poses[fs::path(im.name).filename().string()] = {&known->cameras.at(im.camera_id), &im};
  std::vector<ViewMeta> metas;
  for (const auto& img : in.images) {
    auto it = poses.find(fs::path(img).filename().string());
    metas.push_back(it != poses.end() ? meta_from_pose(*it->second.first, *it->second.second, 0.0)
                                      : meta_from_sidecar(img, fb));
  }
  const size_t k = most_nadir(metas);
  const cv::Mat image = read_image(in.images[k], cv::IMREAD_COLOR);
  const Orthorectified o = orthorectify(image, metas[k], fb);
  RenderResult res;
  auto& s = res.sidecar;
  s["path"] = "perspective";
  s["reason"] = reason;
  s["view"] = in.images[k];
  s["view_meta"] = {{"pitch_deg", metas[k].pitch_deg}, {"altitude_m", metas[k].altitude_m},
                    {"fov_deg", metas[k].fov_deg},     {"yaw_deg", metas[k].yaw_deg},
                    {"has_yaw", metas[k].has_yaw},     {"source", metas[k].source}};
  s["resolution_m"] = o.gsd_m;
  s["size"] = {o.image.rows, o.image.cols};
  s["hole_fraction"] = static_cast<double>(cv::countNonZero(o.holes)) / (o.holes.rows * o.holes.cols);
  res.image = finish(o.image, o.holes, fin, s);
  res.debug["rectified"] = o.image;
  res.debug["holes"] = o.holes;
  if (per_image)
    for (size_t i = 0; i < in.images.size(); ++i) {
      const Orthorectified oi = i == k ? o : orthorectify(read_image(in.images[i], cv::IMREAD_COLOR), metas[i], fb);
      nlohmann::json si;
      res.per_image[fs::path(in.images[i]).filename().string()] = finish(oi.image, oi.holes, fin, si);
    }
  s["timings_s"] = {{"total", seconds_since(t0)}};
  return res;
}

}  // namespace

RenderResult render_perspective(const RenderInput& in, const FallbackOptions& fb, const FinishOptions& fin,
                                const std::string& reason) {
  check_images(in);
  return perspective_impl(in, fb, fin, reason, nullptr);
}

RenderResult render_ortho(const RenderInput& in, const OrthoOptions& o) {
  const auto t_all = SteadyClock::now();
  check_images(in);
  nlohmann::json timings;
  OrthoGeometry g;
  auto fallback = [&](const std::string& reason) {
    if (!o.use_fallback) throw Error("render: " + reason);
    spdlog::info("render: {}; taking the perspective fallback", reason);
    RenderResult r = perspective_impl(in, o.fallback, o.finish, reason, g.has_known ? &g.known : nullptr, o.per_image);
    r.sidecar["attempted"] = g.source;
    if (!g.colmap_info.is_null()) r.sidecar["colmap"] = g.colmap_info;
    return r;
  };

  // 1. Geometry.
  auto t0 = SteadyClock::now();
  nlohmann::json fusion_info;
  std::string failure;
  g = ortho_geometry(in, o, timings, fusion_info, failure);
  if (!failure.empty()) return fallback(failure);
  timings["geometry"] = seconds_since(t0);
  if (g.cloud.size() < static_cast<size_t>(o.min_cloud_points))
    return fallback("the cloud has " + std::to_string(g.cloud.size()) + " points (need " +
                    std::to_string(o.min_cloud_points) + ")");

  // 2. Ground plane and scale. A non-metric cloud is first brought near metres (cameras about
  // `assumed_altitude_m` from the scene) so that the RANSAC threshold means what it says; the
  // fitted plane then gives the exact scale from the cameras' median height above it.
  t0 = SteadyClock::now();
  double pre = 1.0;
  if (!g.metric && !g.centers.empty()) {
    Eigen::Vector3d c0(0, 0, 0);
    for (const auto& p : g.cloud.xyz) c0 += Eigen::Vector3d(p[0], p[1], p[2]);
    c0 /= static_cast<double>(g.cloud.size());
    std::vector<double> d;
    for (const auto& c : g.centers) d.push_back((c - c0).norm());
    if (median(d) > 0) pre = o.assumed_altitude_m / median(d);
  }
  PointCloud fit_cloud = g.cloud;
  for (auto& p : fit_cloud.xyz)
    for (auto& x : p) x = static_cast<float>(x * pre);
  std::vector<Eigen::Vector3d> fit_centers;
  for (const auto& c : g.centers) fit_centers.push_back(c * pre);
  GroundPlane plane = fit_ground_plane(fit_cloud, o.plane, fit_centers, g.first_right);
  timings["plane"] = seconds_since(t0);
  nlohmann::json heading;
  if (o.heading_from_flight_log && plane.holds) heading = turn_to_flight_log(plane, in, g.poses);
  if (!plane.holds)
    return fallback("the ground plane fit does not hold (" + std::to_string(plane.inliers) + " inliers of " +
                    std::to_string(plane.fitted) + " points)");
  double post = 1.0;
  std::vector<double> cam_h;
  for (const auto& c : fit_centers) cam_h.push_back(plane.to_plane(c)[2]);
  if (!g.metric && !cam_h.empty()) {
    const double hm = median(cam_h);
    if (hm <= 0) return fallback("the cameras lie below the fitted ground plane");
    post = o.assumed_altitude_m / hm;
  }
  const double scale = pre * post;
  RasterOptions raster = o.raster;

  // 3. Plane coordinates, centre, extent, resolution.
  t0 = SteadyClock::now();
  std::vector<Eigen::Vector3f> uvh(g.cloud.size());
  for (size_t i = 0; i < g.cloud.size(); ++i) {
    const auto& p = g.cloud.xyz[i];
    uvh[i] = (plane.to_plane(Eigen::Vector3d(p[0], p[1], p[2]) * pre) * post).cast<float>();
  }
  // A noisy reconstruction's ground is thicker than the nominal band: widen the band to
  // `ground_band_sigmas` robust standard deviations (1.4826 MAD) of the heights near the plane.
  if (o.ground_band_sigmas > 0) {
    std::vector<double> near;
    for (const auto& p : uvh)
      if (std::abs(p[2]) < 3.0) near.push_back(p[2]);
    const double med = median(near);
    for (double& x : near) x = std::abs(x - med);
    raster.ground_band_m = std::max(o.raster.ground_band_m, o.ground_band_sigmas * 1.4826 * median(near));
  }
  const double b = raster.ground_band_m;
  CenterMode mode = o.center;
  if (mode == CenterMode::Auto) mode = g.centers.size() >= 2 ? CenterMode::LookAt : CenterMode::Cloud;
  double cu = 0, cvv = 0;
  double bbox_u = 0, bbox_v = 0;  // center: bbox, the box's sides
  if (mode == CenterMode::Bbox) {
    double u0 = uvh.front()[0], u1 = u0, v0 = uvh.front()[1], v1 = v0;
    for (const auto& p : uvh) {
      u0 = std::min<double>(u0, p[0]);
      u1 = std::max<double>(u1, p[0]);
      v0 = std::min<double>(v0, p[1]);
      v1 = std::max<double>(v1, p[1]);
    }
    cu = (u0 + u1) / 2;
    cvv = (v0 + v1) / 2;
    bbox_u = u1 - u0;
    bbox_v = v1 - v0;
  } else if (mode == CenterMode::LookAt && g.centers.size() >= 2) {
    const Eigen::Vector3d q = plane.to_plane(look_at(fit_centers, g.forwards)) * post;
    cu = q[0];
    cvv = q[1];
  } else if (mode == CenterMode::Point) {
    const Eigen::Vector3d q =
        plane.to_plane(Eigen::Vector3d(o.center_point[0], o.center_point[1], o.center_point[2]) * pre) * post;
    cu = q[0];
    cvv = q[1];
  } else {
    std::vector<double> us, vs;
    for (const auto& p : uvh)
      if (std::abs(p[2]) <= b) {
        us.push_back(p[0]);
        vs.push_back(p[1]);
      }
    cu = median(us);
    cvv = median(vs);
  }
  double extent = mode == CenterMode::Bbox ? std::max(bbox_u, bbox_v) : o.extent_m;
  if (extent <= 0 && g.centers.size() >= 2) {
    // An orbit sees its inside from every view: span the cameras' median ground distance.
    std::vector<double> dist;
    for (const auto& c : fit_centers) {
      const Eigen::Vector3d q = plane.to_plane(c) * post;
      dist.push_back(std::hypot(q[0] - cu, q[1] - cvv));
    }
    extent = 2 * o.orbit_extent_factor * median(dist);
  }
  if (extent <= 0) {
    std::vector<double> cheb;
    for (const auto& p : uvh)
      if (std::abs(p[2]) <= b) cheb.push_back(std::max(std::abs(p[0] - cu), std::abs(p[1] - cvv)));
    extent = 2 * quantile(cheb, 0.75);
  }
  extent = std::max(extent, 10.0);
  const double extent_u = mode == CenterMode::Bbox ? std::max(bbox_u, 10.0) : extent;
  const double extent_v = mode == CenterMode::Bbox ? std::max(bbox_v, 10.0) : extent;
  std::vector<Eigen::Vector2f> ground_uv;
  for (const auto& p : uvh)
    if (std::abs(p[2]) <= b && std::abs(p[0] - cu) <= extent_u / 2 && std::abs(p[1] - cvv) <= extent_v / 2)
      ground_uv.emplace_back(p[0], p[1]);
  const ResolutionEstimate res_est = estimate_resolution(ground_uv, extent_u, extent_v, raster);
  const OrthoGrid grid = make_grid(cu, cvv, extent_u, extent_v, res_est.r, raster.supersample);
  // Clipped to r_max, a sparse cloud's points lie farther apart than the splats reach: widen them.
  if (o.adaptive_splats && res_est.r_formula > res_est.r)
    raster.splat_radius_px = std::min(16.0, raster.splat_radius_px * res_est.r_formula / res_est.r);

  // 4. Layers.
  const LayerImages layers = rasterize_layers(uvh, g.cloud.rgb, grid, raster, in.debug);
  timings["raster"] = seconds_since(t0);
  if (layers.hole_fraction > o.max_hole_fraction)
    return fallback("the orthophoto would be " + std::to_string(static_cast<int>(100 * layers.hole_fraction)) +
                    "% holes");

  // 5. Finishing: the ground as the views see it where the cloud left holes, then inpainting.
  t0 = SteadyClock::now();
  RenderResult res;
  auto& s = res.sidecar;
  cv::Mat raw = layers.image, holes = layers.holes;
  const auto cropped_share = [&](const cv::Mat& m) {
    const cv::Mat kept = center_crop(m, o.finish.crop_fraction);
    return static_cast<double>(cv::countNonZero(kept)) / std::max(1, kept.rows * kept.cols);
  };
  const double cloud_holes_cropped = cropped_share(layers.holes);
  if (o.ground_fill && !g.poses.images.empty()) {
    raw = layers.image.clone();
    holes = layers.holes.clone();
    const GroundFillReport gf = fill_holes_from_ground_plane(raw, holes, grid, plane, pre, post, g.poses, in.images,
                                                             o.ground_fill_min_elevation_deg);
    s["ground_fill"] = {{"filled_pixels", gf.filled},
                        {"holes_left", gf.holes_left},
                        {"views", gf.views},
                        {"cloud_hole_fraction_cropped", cloud_holes_cropped}};
    timings["ground_fill"] = seconds_since(t0);
  }
  res.image = finish(raw, holes, o.finish, s);
  timings["finish"] = seconds_since(t0);
  if (o.per_image) {
    // Each image's own framing of the place's cloud: where its optical axis meets the ground.
    t0 = SteadyClock::now();
    nlohmann::json framings = nlohmann::json::array();
    for (size_t i = 0; i < fit_centers.size() && i < g.names.size(); ++i) {
      const Eigen::Vector3d c = plane.to_plane(fit_centers[i]) * post;
      const Eigen::Vector3d f(g.forwards[i].dot(plane.u), g.forwards[i].dot(plane.v), g.forwards[i].dot(plane.normal));
      double iu = cu, iv = cvv, side = extent;
      if (f[2] < -1e-3 && c[2] > 0) {  // looks down at the plane: its look-at point on it
        const double t = -c[2] / f[2];
        iu = c[0] + t * f[0];
        iv = c[1] + t * f[1];
        if (o.extent_m <= 0 && mode != CenterMode::Bbox)
          side = std::max(10.0, 2 * o.orbit_extent_factor * std::hypot(iu - c[0], iv - c[1]));
      }
      const OrthoGrid gi = make_grid(iu, iv, side, side, res_est.r, raster.supersample);
      LayerImages li = rasterize_layers(uvh, g.cloud.rgb, gi, raster, false);
      if (o.ground_fill && !g.poses.images.empty())
        fill_holes_from_ground_plane(li.image, li.holes, gi, plane, pre, post, g.poses, in.images,
                                     o.ground_fill_min_elevation_deg);
      nlohmann::json si;
      res.per_image[g.names[i]] = finish(li.image, li.holes, o.finish, si);
      framings.push_back({{"image", g.names[i]},
                          {"center_uv_m", {iu, iv}},
                          {"extent_m", side},
                          {"hole_fraction", static_cast<double>(cv::countNonZero(li.holes)) /
                                                std::max(1, li.holes.rows * li.holes.cols)}});
    }
    s["per_image"] = framings;
    timings["per_image"] = seconds_since(t0);
  }
  timings["total"] = seconds_since(t_all);

  s["path"] = "ortho_layered";
  s["reason"] = "";
  s["geometry"] = g.source;
  if (!fusion_info.is_null()) s["fusion"] = fusion_info;
  if (!g.colmap_info.is_null()) s["colmap"] = g.colmap_info;
  s["plane"] = {{"normal", {plane.normal[0], plane.normal[1], plane.normal[2]}},
                {"origin", {plane.origin[0], plane.origin[1], plane.origin[2]}},
                // The fit ran on the cloud times the pre-scale: the origin in the model's own units.
                {"origin_model", {plane.origin[0] / pre, plane.origin[1] / pre, plane.origin[2] / pre}},
                {"u", {plane.u[0], plane.u[1], plane.u[2]}},
                {"inliers", plane.inliers},
                {"fitted", plane.fitted},
                {"rmse", plane.rmse},
                {"flipped", plane.flipped}};
  if (!heading.is_null()) s["heading"] = heading;
  // The registered view that looks most steeply down: the one to set beside the prompt.
  for (size_t i = 0; i < g.forwards.size() && i < g.names.size(); ++i) {
    const double off = std::acos(std::clamp(-g.forwards[i].normalized().dot(plane.normal), -1.0, 1.0)) * 180 / M_PI;
    if (!s.contains("nadir_view") || off < s["nadir_view"]["off_nadir_deg"].get<double>())
      s["nadir_view"] = {{"image", g.names[i]}, {"off_nadir_deg", off}};
  }
  s["scale_to_m"] = scale;
  s["ground_band_m"] = raster.ground_band_m;
  s["splat_radius_px"] = raster.splat_radius_px;
  s["metric"] = g.metric;
  s["center_uv_m"] = {cu, cvv};
  s["extent_m"] = extent;
  s["resolution"] = {{"r_m", res_est.r},
                     {"r_formula_m", res_est.r_formula},
                     {"ground_area_m2", res_est.area_m2},
                     {"ground_points", res_est.ground_points},
                     {"clipped_min", res_est.clipped_min},
                     {"clipped_max", res_est.clipped_max},
                     {"clipped_pixels", res_est.clipped_pixels}};
  s["size"] = {grid.height, grid.width};
  s["supersample"] = grid.supersample;
  s["points"] = {{"cloud", g.cloud.size()},
                 {"roof", layers.roof_points},
                 {"ground", layers.ground_points},
                 {"dropped", layers.dropped_points}};
  // Holes before inpainting: what the cloud left, less what the ground fill gave.
  s["hole_fraction"] = static_cast<double>(cv::countNonZero(holes)) / std::max(1, holes.rows * holes.cols);
  s["hole_fraction_cropped"] = cropped_share(holes);
  s["timings_s"] = timings;

  if (in.debug) {
    res.debug["roof"] = layers.roof;
    res.debug["ground"] = layers.ground;
    res.debug["occupancy"] = layers.roof_alpha;
  }
  res.debug["holes"] = holes;
  res.debug["raw"] = raw;
  if (in.debug && o.ground_fill) res.debug["cloud_holes"] = layers.holes;
  res.cloud = std::move(g.cloud);
  res.poses = std::move(g.poses);
  return res;
}

}  // namespace dul
