// dul descriptors [CFG.yaml] [key=value ...] --checkpoint CKPT | --bundle DIR --out DIR [--split eval|val]
// Writes, per evaluation set (a folder per SUES-200 altitude), the four lists of the benchmark as
// float32 .npy (N x D, L2-normalised) with <list>_labels.npy (int64) and <list>_paths.txt:
// query_drone, gallery_satellite (drone -> satellite) and query_satellite, gallery_drone
// (satellite -> drone); `dul eval-descriptors` scores any pair of them.
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "apps/command.h"
#include "apps/model_source.h"
#include "retrieval/dataset_eval.h"

namespace fs = std::filesystem;

namespace dul::apps {

Runner setup_descriptors(CLI::App& sub) {
  struct Args {
    ModelSourceArgs src;
    std::string out, split = "eval";
  };
  auto a = std::make_shared<Args>();
  add_model_source(sub, a->src);
  sub.add_option("--out", a->out, "output folder")->required();
  sub.add_option("--split", a->split, "eval or val (the held-out places, data.val_places)")->capture_default_str();
  return [a] {
    LoadedModel m = load_model_source(a->src);
    auto data = dataset_of(m.config.config);
    DatasetEvalOptions o = m.config.config.eval;
    o.max_queries = 0;
    for (const SetDescriptors& s : extract_sets(m.model, *data, sets_of_split(*data, a->split), o)) {
      const fs::path dir = fs::path(a->out) / s.name;
      fs::create_directories(dir);
      write_descriptor_set((dir / "query_drone").string(), pick_rows(s.drone, s.query_drone));
      write_descriptor_set((dir / "gallery_satellite").string(), pick_rows(s.satellite, s.gallery_satellite));
      write_descriptor_set((dir / "query_satellite").string(), pick_rows(s.satellite, s.query_satellite));
      write_descriptor_set((dir / "gallery_drone").string(), pick_rows(s.drone, s.gallery_drone));
      fmt::print("{}: {} drone queries, {} satellite gallery, {} satellite queries, {} drone gallery, D = {}\n", dir.string(),
                 s.query_drone.size(), s.gallery_satellite.size(), s.query_satellite.size(), s.gallery_drone.size(),
                 s.drone.descriptors.size(1));
    }
    return 0;
  };
}

}  // namespace dul::apps
