#include "datasets/synthetic/stage1_views.h"

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/config/fields.h"
#include "core/config/yaml_io.h"
#include "core/error.h"
#include "core/io/image_io.h"
#include "core/runtime/parallel.h"
#include "core/runtime/progress.h"
#include "datasets/synthetic/world.h"

namespace fs = std::filesystem;

namespace dul::synth {

std::string stage1_views_folder(int size) { return "views_" + std::to_string(size); }

namespace {

// One place's cameras at the world's own size, then re-sized: the same poses and field of view.
struct ViewSet {
  fs::path dir;  // the place's ground-truth folder (with the altitude for SUES-200)
  std::vector<PinholeCamera> cams;
  std::vector<std::string> names;
};

std::vector<ViewSet> place_views(const SynthOptions& o, const Scene& sc, const fs::path& gt) {
  std::vector<ViewSet> out;
  if (o.format == "university1652") {
    ViewSet v{gt, university_cameras(o, sc, sc.seed), {}};
    for (size_t k = 0; k < v.cams.size(); ++k) v.names.push_back(fmt::format("image-{:02d}.jpeg", k + 1));
    out.push_back(std::move(v));
  } else {
    for (int h : o.sues_altitudes) {
      ViewSet v{gt / std::to_string(h), sues_cameras(o, sc, h, sc.seed), {}};
      for (size_t k = 0; k < v.cams.size(); ++k) v.names.push_back(fmt::format("{}.jpg", k));
      out.push_back(std::move(v));
    }
  }
  return out;
}

}  // namespace

int write_stage1_views(const std::string& root_dir, int size, int jobs) {
  if (size < 16) throw Error(fmt::format("stage-1 views: size must be at least 16 px, got {}", size));
  const fs::path root(root_dir);
  SynthOptions o = recorded_options(root);
  o.drone_size = size;
  const WorldIds ids = world_ids(o);
  std::vector<std::string> places = ids.train;
  places.insert(places.end(), ids.test.begin(), ids.test.end());
  places.insert(places.end(), ids.distractors.begin(), ids.distractors.end());
  const Palette palette = make_palette(o.scene, static_cast<uint64_t>(o.seed));
  const std::string folder = stage1_views_folder(size);

  std::atomic<int> rendered{0};
  Progress progress("stage-1 views", static_cast<int64_t>(places.size()), {10.0, 0.1, 24, "place"});
  parallel_for(static_cast<int64_t>(places.size()), jobs, [&](int64_t k) {
    const std::string& id = places[static_cast<size_t>(k)];
    // The scene and sun exactly as write_world made them (the same seeds).
    const Scene sc = generate_scene(o.scene, palette, place_seed(o.seed, id));
    const std::vector<uint8_t> lit = compute_shadows(sc, o.drone_light);
    for (const ViewSet& v : place_views(o, sc, root / "synthetic" / id)) {
      const fs::path dst = v.dir / folder, tmp = v.dir / (folder + ".tmp");
      if (fs::exists(dst)) continue;
      fs::remove_all(tmp);
      fs::create_directories(tmp);
      // One ray per pixel: at these sizes the views are sharp enough, and SIFT prefers them unblurred.
      for (size_t c = 0; c < v.cams.size(); ++c)
        write_image((tmp / v.names[c]).string(), render_view(sc, lit, o.drone_light, v.cams[c], 1).color,
                    o.jpeg_quality);
      fs::rename(tmp, dst);
      rendered += static_cast<int>(v.cams.size());
    }
    progress.advance();
  });
  progress.finish();
  return rendered.load();
}

}  // namespace dul::synth
