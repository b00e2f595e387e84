// COLMAP as a subprocess: feature extraction, exhaustive or sequential matching, mapping, and
// (when the build has CUDA) undistortion, patch-match stereo and stereo fusion. Headless
// (QT_QPA_PLATFORM=offscreen), CPU flags when COLMAP has no CUDA, a timeout per step, and every
// step's log kept in the work folder. Exhaustive matching is by default dul's own LibTorch
// matcher (geometry/sift_matching.h: COLMAP's rule, as matrix products), whose matches COLMAP's
// matches_importer verifies (one importer per thread, each on a share of the pairs, in a copy of
// the database merged back after); `matching: colmap` runs COLMAP's own matcher instead.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/formats/colmap_model.h"
#include "geometry/colmap_database.h"

namespace dul {

enum class Matcher { Exhaustive, Sequential };
inline const EnumTable<Matcher>& enum_table(Matcher) {
  static const EnumTable<Matcher> t = {{"exhaustive", Matcher::Exhaustive}, {"sequential", Matcher::Sequential}};
  return t;
}
enum class DescriptorMatching { Libtorch, Colmap };
inline const EnumTable<DescriptorMatching>& enum_table(DescriptorMatching) {
  static const EnumTable<DescriptorMatching> t = {{"libtorch", DescriptorMatching::Libtorch},
                                                  {"colmap", DescriptorMatching::Colmap}};
  return t;
}
enum class DenseMode { Auto, Off, On };
inline const EnumTable<DenseMode>& enum_table(DenseMode) {
  static const EnumTable<DenseMode> t = {{"auto", DenseMode::Auto}, {"off", DenseMode::Off}, {"on", DenseMode::On}};
  return t;
}

struct ColmapOptions {
  std::string executable = "colmap";
  Matcher matcher = Matcher::Exhaustive;
  DescriptorMatching matching = DescriptorMatching::Libtorch;
  DenseMode dense = DenseMode::Auto;  // auto: COLMAP's dense pipeline only when its build has CUDA
  std::string camera_model = "SIMPLE_RADIAL";
  bool single_camera = true;  // one camera for all views of a place (one UAV)
  int max_image_size = 1600;
  int max_num_features = 8192;
  double timeout_s = 900;  // per step
  int threads = 0;         // 0: every core
  int min_registered = 3;  // fewer registered views: reconstruction failed
  int min_points = 50;     // fewer sparse points: reconstruction failed
  // COLMAP's mapper is deterministic for one --random_seed, and which seeds end in a model of 2
  // views varies with the matches (COLMAP 3.10's geometric verification is not seeded): an
  // attempt that fails or registers too few views is retried with the next seed, and the best
  // model of all attempts is kept.
  int mapper_attempts = 5;
  int random_seed = 0;             // the first attempt's --random_seed; attempt k uses seed + k
  double complete_fraction = 0.8;  // an attempt registering at least this share of the views ends the retries
  // Pairs with fewer verified matches join no views (COLMAP's own Mapper.min_num_matches, which
  // this sets too): views in no pair with the largest such group cannot be registered with it.
  int min_pair_inliers = 15;

  template <class V>
  void visit(V& v) {
    v("executable", executable, "the colmap program (name on PATH or path)");
    v("matcher", matcher, "exhaustive (small sets, orbits) or sequential (video-like sequences)");
    v("matching", matching,
      "who matches the descriptors of every pair (exhaustive): libtorch (dul, COLMAP's rule as matrix products; "
      "COLMAP verifies) or colmap (COLMAP's own matcher)");
    v("dense", dense, "auto: COLMAP's dense stereo when its build has CUDA; on; off");
    v("camera_model", camera_model, "COLMAP camera model of the images");
    v("single_camera", single_camera, "share one camera between all views of a place");
    v("max_image_size", max_image_size, "SIFT extraction downscales larger images");
    v("max_num_features", max_num_features, "SIFT features per image");
    v("timeout_s", timeout_s, "time limit of each COLMAP step (s)");
    v("threads", threads,
      "threads for COLMAP, and the matches_importer processes that verify dul's matches at once (0: every core); "
      "COLMAP's RANSAC draws, and so the model, differ with it");
    v("min_registered", min_registered, "fewer registered views count as a failed reconstruction");
    v("min_points", min_points, "fewer sparse points count as a failed reconstruction");
    v("mapper_attempts", mapper_attempts,
      "attempts of the incremental mapper, each with the next random seed; the best model is kept");
    v("random_seed", random_seed, "COLMAP --random_seed of the first mapper attempt (attempt k: seed + k)");
    v("complete_fraction", complete_fraction,
      "an attempt registering this share of the reachable views (the largest group joined by verified matches) is kept "
      "without more attempts");
    v("min_pair_inliers", min_pair_inliers,
      "verified matches a pair of views needs to join them into one scene (COLMAP's Mapper.min_num_matches)");
  }
  void validate() const {
    require(timeout_s > 0, "timeout_s", "must be > 0");
    require(min_registered >= 2, "min_registered", "must be >= 2");
    require(max_image_size >= 16, "max_image_size", "must be >= 16, got {}", max_image_size);
    require(max_num_features >= 1, "max_num_features", "must be >= 1, got {}", max_num_features);
    require(threads >= 0, "threads", "must be >= 0 (0: every core), got {}", threads);
    require(min_points >= 0, "min_points", "must be >= 0, got {}", min_points);
    require(mapper_attempts >= 1, "mapper_attempts", "must be >= 1, got {}", mapper_attempts);
    require(random_seed >= 0, "random_seed", "must be >= 0, got {}", random_seed);
    require(complete_fraction > 0 && complete_fraction <= 1, "complete_fraction", "must be in (0, 1], got {}",
            complete_fraction);
    require(matcher == Matcher::Exhaustive || matching == DescriptorMatching::Colmap, "matching",
            "libtorch matches every pair; with matcher: sequential set matching: colmap");
    require(min_pair_inliers >= 1, "min_pair_inliers", "must be >= 1, got {}", min_pair_inliers);
  }
};

struct ColmapResult {
  bool ok = false;
  std::string reason;     // why it failed (or "")
  std::string model_dir;  // the sparse model with the most registered views (<work>/sparse/0)
  colmap::Model model;
  std::string fused_ply;  // dense cloud, when the dense pipeline ran
  int registered = 0;
  int mapper_runs = 0;   // mapper attempts made
  int mapper_seed = -1;  // the --random_seed of the kept model
  // The views (file names) in groups joined by verified matches, the largest first (empty when
  // the database could not be read). More than one group: the folder mixes places, or some
  // views overlap too little; only the largest group can be reconstructed as one model.
  std::vector<std::vector<std::string>> scene_groups;
  std::string matching;  // who matched: "libtorch" or "colmap"
  // Seconds per step: features, matching, verification (libtorch matching only), mapper (all
  // attempts), dense (when it ran).
  std::map<std::string, double> step_seconds;
  double seconds = 0;
};

// Whether this COLMAP build has CUDA (its help banner says "with CUDA" or "without CUDA").
bool colmap_has_cuda(const std::string& executable);

ColmapResult run_colmap(const std::vector<std::string>& images, const std::string& work_dir, const ColmapOptions& o);

}  // namespace dul
