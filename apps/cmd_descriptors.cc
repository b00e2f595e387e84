// dul descriptors [CFG.yaml] [key=value ...] --checkpoint CKPT | --bundle DIR --out DIR [--split eval|val]
// Writes, per evaluation set (a folder per SUES-200 altitude), the four lists of the benchmark as
// float32 .npy (N x D, L2-normalised) with <list>_labels.npy (int64) and <list>_paths.txt:
// query_drone, gallery_satellite (drone -> satellite) and query_satellite, gallery_drone
// (satellite -> drone); `dul eval-descriptors` scores any pair of them.
#include <filesystem>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apps/cmd_descriptors.h"
#include "apps/model_source.h"
#include "core/io/atomic_file.h"
#include "core/io/folder_lock.h"
#include "core/train/signals.h"
#include "retrieval/dataset_eval.h"
#include "retrieval/descriptor_io.h"

namespace fs = std::filesystem;

namespace dul::apps {
namespace {

// `incoming` replaces `final_dir` (a set, or the whole --out when the set has no name): the old
// set's files go, the new ones arrive by rename.
const char* const kLists[] = {"query_drone", "gallery_satellite", "query_satellite", "gallery_drone"};

// The marker stands while old and new files are exchanged, so a set stopped halfway is refused
// by every reader (retrieval/descriptor_io.h) instead of read as a mix.
void swap_in_set(const fs::path& incoming, const fs::path& final_dir) {
  fs::create_directories(final_dir);
  const fs::path marker = final_dir / kDescriptorSwapMarker;
  write_file_atomic(marker.string(), "a new descriptor set is being swapped in from " + incoming.string() + "\n");
  // Only the set's own files go: --out may be a folder that holds other things (a bundle).
  for (const char* list : kLists)
    for (const char* ext : {".npy", "_labels.npy", "_paths.txt"}) fs::remove(final_dir / (std::string(list) + ext));
  for (const auto& e : fs::directory_iterator(incoming)) fs::rename(e.path(), final_dir / e.path().filename());
  fs::remove_all(incoming);
  fs::remove(marker);
}

}  // namespace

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
    install_stop_handlers();  // a signal stops it between units of work: exit 128+N, what is done kept
    // Locked and made before the work (a folder that cannot be made fails at once). Each set is
    // written beside the old one and swapped in whole: a failed run leaves the old set intact,
    // never one that mixes two checkpoints.
    const FolderLock lock = FolderLock::acquire(a->out, "dul descriptors");
    remove_stale_temporaries(a->out);
    for (const auto& e : fs::directory_iterator(a->out))
      if (e.is_directory() && e.path().filename().string().rfind(".incoming-", 0) == 0) fs::remove_all(e.path());
    LoadedModel m = load_model_source(a->src);
    auto data = dataset_of(m.config.config);
    DatasetEvalOptions o = m.config.config.eval;
    o.max_queries = 0;
    for (const SetDescriptors& s : extract_sets(m.model, *data, sets_of_split(*data, a->split), o)) {
      const fs::path final_dir = fs::path(a->out) / s.name;
      const fs::path dir = fs::path(a->out) / (".incoming-" + (s.name.empty() ? std::string("set") : s.name));
      fs::remove_all(dir);
      fs::create_directories(dir);
      write_descriptor_set((dir / "query_drone").string(), pick_rows(s.drone, s.query_drone));
      write_descriptor_set((dir / "gallery_satellite").string(), pick_rows(s.satellite, s.gallery_satellite));
      write_descriptor_set((dir / "query_satellite").string(), pick_rows(s.satellite, s.query_satellite));
      write_descriptor_set((dir / "gallery_drone").string(), pick_rows(s.drone, s.gallery_drone));
      swap_in_set(dir, final_dir);
      fmt::print("{}: {} drone queries, {} satellite gallery, {} satellite queries, {} drone gallery, D = {}\n",
                 final_dir.string(), s.query_drone.size(), s.gallery_satellite.size(), s.query_satellite.size(),
                 s.gallery_drone.size(), s.drone.descriptors.size(1));
    }
    return 0;
  };
}

const CommandSetup kDescriptorsSetup("descriptors", setup_descriptors, Reach::TorchOnly);

}  // namespace dul::apps
