#include "datasets/synthetic/world.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <numeric>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "core/config/fields.h"
#include "core/config/yaml_io.h"
#include "core/error.h"
#include "core/formats/colmap_model.h"
#include "core/io/atomic_file.h"
#include "core/io/image_io.h"
#include "core/runtime/parallel.h"
#include "core/runtime/progress.h"
#include "core/runtime/rng.h"
#include "core/runtime/stopwatch.h"
#include "core/train/signals.h"

namespace fs = std::filesystem;

namespace dul::synth {

void SynthOptions::validate() const {
  require(format == "university1652" || format == "sues200", "format", "must be university1652 or sues200, got '{}'",
          format);
  require(train_places >= 1 && test_places >= 1 && distractor_places >= 0, "train_places",
          "needs at least one training and one test place");
  require(train_places + test_places + distractor_places <= 1652, "train_places",
          "University-1652 ids stop at 1651: at most 1652 places");
  require(scenes >= 2 && scenes <= 9999, "scenes", "must lie in [2, 9999], got {}", scenes);
  require(train_fraction > 0 && train_fraction < 1, "train_fraction", "must lie in (0, 1)");
  require(drone_size >= 16 && satellite_size >= 16, "drone_size", "images must be at least 16 px");
  require(fov_deg > 5 && fov_deg < 150, "fov_deg", "must lie in (5, 150)");
  require(!altitudes_m.empty() && altitudes_m.size() == pitches_deg.size(), "pitches_deg",
          "needs one pitch per altitude ({} altitudes, {} pitches)", altitudes_m.size(), pitches_deg.size());
  for (double p : pitches_deg) require(p > 5 && p <= 90, "pitches_deg", "pitches must lie in (5, 90], got {}", p);
  require(azimuth_steps >= 1 && azimuth_steps <= 99, "azimuth_steps", "must lie in [1, 99]");
  require(!sues_altitudes.empty(), "sues_altitudes", "must not be empty");
  require(supersample >= 1 && supersample <= 8, "supersample", "must lie in [1, 8]");
  require(satellite_extent_m > 0 && satellite_extent_m <= scene.extent_m, "satellite_extent_m",
          "must lie in (0, scene.extent_m]");
  require(cloud_spacing_m > 0, "cloud_spacing_m", "must be > 0");
  require(jpeg_quality >= 50 && jpeg_quality <= 100, "jpeg_quality", "must lie in [50, 100]");
  reconstruction.validate();
  require(altitude_jitter >= 0 && altitude_jitter <= 0.5, "altitude_jitter", "must lie in [0, 0.5], got {}",
          altitude_jitter);
  require(flight_log_compass_error_deg <= 90, "flight_log_compass_error_deg", "must be at most 90, got {}",
          flight_log_compass_error_deg);
}

namespace {

std::vector<std::string> sorted_ids(std::vector<int> nums) {
  std::sort(nums.begin(), nums.end());
  std::vector<std::string> out;
  for (int n : nums) out.push_back(fmt::format("{:04d}", n));
  return out;
}

cv::Vec3d look_target(const Scene& sc) {
  const Building& t = sc.buildings.front();
  return {t.cx, t.cy, 0.4 * t.height};
}

std::vector<PinholeCamera> orbit(const SynthOptions& o, const Scene& sc, double altitude, double pitch_deg,
                                 double azimuth_offset) {
  std::vector<PinholeCamera> cams;
  const cv::Vec3d target = look_target(sc);
  const double rise = altitude - target[2];
  const double radius = rise / std::tan(pitch_deg * M_PI / 180.0);
  for (int k = 0; k < o.azimuth_steps; ++k) {
    const double az = azimuth_offset + 2 * M_PI * k / o.azimuth_steps;
    const cv::Vec3d eye(target[0] + radius * std::cos(az), target[1] + radius * std::sin(az), altitude);
    cams.push_back(PinholeCamera::look_at(eye, target, o.fov_deg, o.drone_size, o.drone_size));
  }
  return cams;
}

// 16-bit depth in centimetres (0 where the ray sees the sky).
cv::Mat depth_png(const cv::Mat& depth_m) {
  cv::Mat out(depth_m.size(), CV_16U);
  for (int r = 0; r < depth_m.rows; ++r)
    for (int c = 0; c < depth_m.cols; ++c)
      out.at<uint16_t>(r, c) =
          static_cast<uint16_t>(std::clamp(std::lround(depth_m.at<float>(r, c) * 100.0), 0L, 65535L));
  return out;
}

void link_or_copy(const fs::path& from, const fs::path& to) {
  fs::create_directories(to.parent_path());
  std::error_code ec;
  fs::remove(to, ec);
  fs::create_hard_link(from, to, ec);
  if (ec) fs::copy_file(from, to, fs::copy_options::overwrite_existing);
}

nlohmann::ordered_json scene_json(const Scene& sc, const SynthOptions& o, const std::string& id) {
  nlohmann::ordered_json j;
  j["id"] = id;
  j["seed"] = sc.seed;
  j["extent_m"] = sc.extent;
  j["cell_m"] = sc.cell;
  j["frame"] = "x east, y north, z up (m); origin at the detailed area's south-west corner";
  j["satellite"] = {{"center", {sc.extent / 2, sc.extent / 2}},
                    {"extent_m", o.satellite_extent_m},
                    {"size_px", o.satellite_size},
                    {"gsd_m", o.satellite_extent_m / o.satellite_size},
                    {"orientation", "north up: image rows run south, columns run east"}};
  j["depth_png_scale_m"] = 0.01;
  auto& bs = j["buildings"];
  bs = nlohmann::ordered_json::array();
  for (const Building& b : sc.buildings) {
    const char* shape = b.shape == Footprint::Box ? "box" : (b.shape == Footprint::L ? "L" : "U");
    bs.push_back({{"shape", shape},
                  {"roof", b.roof == Roof::Flat ? "flat" : "gable"},
                  {"center", {b.cx, b.cy}},
                  {"angle_rad", b.angle},
                  {"half_extents", {b.half_a, b.half_b}},
                  {"height_m", b.height},
                  {"ridge_m", b.ridge},
                  {"roof_style", b.roof_style},
                  {"facade_style", b.facade_style}});
  }
  return j;
}

void write_json(const std::string& path, const nlohmann::ordered_json& j) { write_file_atomic(path, j.dump(2) + "\n"); }

struct PlaceJob {
  std::string id;
  std::vector<fs::path> drone_dirs;       // University-1652: every folder that lists this place's drone images
  std::vector<fs::path> satellite_files;  // every path of its satellite image
};

// The flight log of one view: the camera's heading as its compass recorded it.
nlohmann::ordered_json flight_log(const PinholeCamera& cam, double compass_error_deg, Rng& rng) {
  const double yaw = std::atan2(cam.R[7], cam.R[6]) * 180 / M_PI + compass_error_deg * rng.normal();
  const double pitch = std::asin(std::clamp(-cam.R[8], -1.0, 1.0)) * 180 / M_PI;
  return {{"yaw_deg", std::remainder(yaw, 360.0)},
          {"pitch_deg", pitch},
          {"yaw_convention", "heading of the optical axis, counter-clockwise from east (deg)"},
          {"compass_error_sigma_deg", compass_error_deg}};
}

// Renders one set of views and writes their images and ground truth.
int write_views(const SynthOptions& o, const Scene& sc, const std::vector<uint8_t>& lit,
                const std::vector<PinholeCamera>& cams, const std::vector<std::string>& names,
                const std::vector<fs::path>& dirs, const fs::path& gt) {
  colmap::Model model;
  Rng compass(mix_seed(sc.seed, 0xc0a55));
  for (size_t v = 0; v < cams.size(); ++v) {
    const ViewRender r = render_view(sc, lit, o.drone_light, cams[v], o.supersample);
    const fs::path first = dirs.front() / names[v];
    write_image(first.string(), r.color, o.jpeg_quality);
    for (size_t d = 1; d < dirs.size(); ++d) link_or_copy(first, dirs[d] / names[v]);
    if (o.flight_log_compass_error_deg >= 0) {
      const fs::path log = fs::path(first).replace_extension(".json");
      write_file_atomic(log.string(), flight_log(cams[v], o.flight_log_compass_error_deg, compass).dump(2) + "\n");
      for (size_t d = 1; d < dirs.size(); ++d)
        link_or_copy(log, fs::path(dirs[d] / names[v]).replace_extension(".json"));
    }
    const std::string stem = fs::path(names[v]).stem().string();
    write_image((gt / "depth" / (stem + ".png")).string(), depth_png(r.depth));
    write_image((gt / "semantics" / (stem + ".png")).string(), r.label);
    const auto id = static_cast<uint32_t>(v + 1);
    model.cameras[id] = cams[v].colmap_camera(id);
    model.images[id] = cams[v].colmap_image(id, id, names[v]);
  }
  write_text_model((gt / "sparse").string(), model);
  return static_cast<int>(cams.size());
}

}  // namespace

PlaceFlight place_flight(const SynthOptions& o, uint64_t seed) {
  Rng rng(mix_seed(seed, 0xf119));
  PlaceFlight f;
  const double heading = rng.uniform(0, 2 * M_PI),
               z = rng.normal();  // both drawn, so each option keeps the other's draw
  if (o.random_heading) f.heading = heading;
  if (o.altitude_jitter > 0) f.altitude_factor = std::exp(o.altitude_jitter * z);
  return f;
}

std::vector<PinholeCamera> university_cameras(const SynthOptions& o, const Scene& sc, uint64_t seed) {
  const PlaceFlight f = place_flight(o, seed);
  std::vector<PinholeCamera> cams;
  for (size_t l = 0; l < o.altitudes_m.size(); ++l) {
    // Stagger the orbits so that no two views share an azimuth.
    const double offset = f.heading + M_PI * static_cast<double>(l) / (o.azimuth_steps * o.altitudes_m.size());
    auto ring = orbit(o, sc, o.altitudes_m[l] * f.altitude_factor, o.pitches_deg[l], offset);
    cams.insert(cams.end(), ring.begin(), ring.end());
  }
  return cams;
}

std::vector<PinholeCamera> sues_cameras(const SynthOptions& o, const Scene& sc, int altitude_name, uint64_t seed) {
  const PlaceFlight f = place_flight(o, seed);
  return orbit(o, sc, altitude_name * o.sues_altitude_scale * f.altitude_factor, o.sues_pitch_deg, f.heading);
}

SynthOptions recorded_options(const std::string& root_dir) {
  const fs::path root(root_dir);
  const fs::path manifest = root / "synthetic" / "manifest.json";
  std::ifstream in(manifest);
  if (!in) throw FormatError(manifest.string() + ": no synthetic world here (manifest missing)");
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json m;
  try {
    m = nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(manifest.string() + ": not JSON (" + e.what() + ")");
  }
  if (!m.contains("options_yaml") || !m["options_yaml"].is_string())
    throw FormatError(manifest.string() + ": no options_yaml (written by an older dul synth?)");
  return parse_options<SynthOptions>(parse_yaml(m["options_yaml"].get<std::string>(), manifest.string()), "");
}

uint64_t place_seed(int64_t world_seed, const std::string& id) {
  return mix_seed(static_cast<uint64_t>(world_seed), static_cast<uint64_t>(std::stoi(id)) + 1);
}

WorldIds world_ids(const SynthOptions& o) {
  WorldIds ids;
  Rng rng(mix_seed(static_cast<uint64_t>(o.seed), 0x1d5));
  if (o.format == "university1652") {
    std::vector<int> all(1652);
    std::iota(all.begin(), all.end(), 0);
    for (size_t k = all.size() - 1; k > 0; --k) std::swap(all[k], all[static_cast<size_t>(rng.next() % (k + 1))]);
    auto take = [&](size_t from, int count) {
      return sorted_ids(
          std::vector<int>(all.begin() + static_cast<long>(from), all.begin() + static_cast<long>(from) + count));
    };
    ids.train = take(0, o.train_places);
    ids.test = take(static_cast<size_t>(o.train_places), o.test_places);
    ids.distractors = take(static_cast<size_t>(o.train_places + o.test_places), o.distractor_places);
  } else {
    std::vector<int> all(static_cast<size_t>(o.scenes));
    std::iota(all.begin(), all.end(), 1);
    for (size_t k = all.size() - 1; k > 0; --k) std::swap(all[k], all[static_cast<size_t>(rng.next() % (k + 1))]);
    const int n_train = std::clamp(static_cast<int>(std::lround(o.train_fraction * o.scenes)), 1, o.scenes - 1);
    ids.train = sorted_ids(std::vector<int>(all.begin(), all.begin() + n_train));
    ids.test = sorted_ids(std::vector<int>(all.begin() + n_train, all.end()));
  }
  return ids;
}

SynthSummary write_world(const SynthOptions& o, const std::string& out_dir) {
  o.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path out(out_dir);
  fs::create_directories(out / "synthetic");
  const Palette palette = make_palette(o.scene, static_cast<uint64_t>(o.seed));
  const WorldIds ids = world_ids(o);
  const bool u1652 = o.format == "university1652";

  // Where each place's files go.
  std::vector<PlaceJob> jobs;
  if (u1652) {
    for (const auto& id : ids.train)
      jobs.push_back({id, {out / "train/drone" / id}, {out / "train/satellite" / id / (id + ".jpg")}});
    for (const auto& id : ids.test)
      jobs.push_back(
          {id,
           {out / "test/query_drone" / id, out / "test/gallery_drone" / id},
           {out / "test/gallery_satellite" / id / (id + ".jpg"), out / "test/query_satellite" / id / (id + ".jpg")}});
    for (const auto& id : ids.distractors)
      jobs.push_back({id, {out / "test/gallery_drone" / id}, {out / "test/gallery_satellite" / id / (id + ".jpg")}});
  } else {
    std::vector<std::string> all = ids.train;
    all.insert(all.end(), ids.test.begin(), ids.test.end());
    std::sort(all.begin(), all.end());
    for (const auto& id : all) jobs.push_back({id, {}, {out / "satellite-view" / id / "0.png"}});
  }
  const std::set<std::string> train_set(ids.train.begin(), ids.train.end());

  SynthSummary summary;
  std::mutex mu;
  Progress progress("synth " + o.format, static_cast<int64_t>(jobs.size()), {10.0, 0.1, 24, "place"});
  parallel_for(static_cast<int64_t>(jobs.size()), o.jobs, [&](int64_t k) {
    throw_if_stopped("synth");
    const PlaceJob& job = jobs[static_cast<size_t>(k)];
    const uint64_t seed = place_seed(o.seed, job.id);
    const Scene sc = generate_scene(o.scene, palette, seed);
    const std::vector<uint8_t> lit_drone = compute_shadows(sc, o.drone_light);
    const bool same_sun = o.drone_light.azimuth_deg == o.satellite_light.azimuth_deg &&
                          o.drone_light.elevation_deg == o.satellite_light.elevation_deg;
    const std::vector<uint8_t> lit_sat = same_sun ? lit_drone : compute_shadows(sc, o.satellite_light);
    const cv::Mat sat = render_satellite(sc, lit_sat, o.satellite_light, o.appearance, o.satellite_extent_m,
                                         o.satellite_size, o.supersample, seed);
    write_image(job.satellite_files.front().string(), sat, o.jpeg_quality);
    for (size_t s = 1; s < job.satellite_files.size(); ++s)
      link_or_copy(job.satellite_files.front(), job.satellite_files[s]);

    const fs::path gt = out / "synthetic" / job.id;
    int drone = 0, sats = 1;
    if (u1652) {
      const auto cams = university_cameras(o, sc, seed);
      std::vector<std::string> names;
      for (size_t v = 0; v < cams.size(); ++v) names.push_back(fmt::format("image-{:02d}.jpeg", v + 1));
      drone += write_views(o, sc, lit_drone, cams, names, job.drone_dirs, gt);
    } else {
      const bool train = train_set.count(job.id) > 0;
      for (int h : o.sues_altitudes) {
        const std::string hs = std::to_string(h);
        const auto cams = sues_cameras(o, sc, h, seed);
        std::vector<std::string> names;
        for (size_t v = 0; v < cams.size(); ++v) names.push_back(fmt::format("{}.jpg", v));
        std::vector<fs::path> dirs = {out / "drone_view_512" / job.id / hs,
                                      out / "Testing" / hs / "gallery_drone" / job.id};
        dirs.push_back(train ? out / "Training" / hs / "drone" / job.id
                             : out / "Testing" / hs / "query_drone" / job.id);
        drone += write_views(o, sc, lit_drone, cams, names, dirs, gt / hs);
        // The satellite is copied into every altitude of the split layout.
        const fs::path sat0 = job.satellite_files.front();
        link_or_copy(sat0, out / "Testing" / hs / "gallery_satellite" / job.id / "0.png");
        link_or_copy(sat0, train ? out / "Training" / hs / "satellite" / job.id / "0.png"
                                 : out / "Testing" / hs / "query_satellite" / job.id / "0.png");
      }
    }
    if (o.write_cloud)
      write_ply((gt / "cloud.ply").string(), scene_cloud(sc, lit_drone, o.drone_light, o.cloud_spacing_m));
    write_json((gt / "scene.json").string(), scene_json(sc, o, job.id));
    {
      std::lock_guard<std::mutex> lock(mu);
      summary.places += 1;
      summary.drone_images += drone;
      summary.satellite_images += sats;
    }
    progress.advance();
  });
  progress.finish();

  nlohmann::ordered_json m;
  m["format"] = o.format;
  m["seed"] = o.seed;
  m["ids"] = {{"train", ids.train}, {"test", ids.test}, {"distractors", ids.distractors}};
  m["counts"] = {{"places", summary.places}, {"drone_images", summary.drone_images}};
  SynthOptions recorded = o;
  recorded.jobs = 0;  // the worker count changes no file, so the manifest does not record it
  m["options_yaml"] = emit_yaml(write_options(recorded));
  m["label_names"] = {"ground", "road", "wall", "roof", "tree", "water"};
  write_json((out / "synthetic" / "manifest.json").string(), m);
  summary.seconds = seconds_since(t0);
  return summary;
}

}  // namespace dul::synth
