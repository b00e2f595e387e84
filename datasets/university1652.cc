// University-1652 (official layout, see docs/datasets.md):
//   train/{drone,satellite,street,google}/<id>/...
//   test/{query_drone,gallery_satellite,query_satellite,gallery_drone,...}/<id>/...
// Drone -> satellite: query_drone against gallery_satellite (701 + 250 distractor places);
// satellite -> drone: query_satellite against gallery_drone. Street views are not used.
#include <filesystem>
#include "datasets/university1652_options.h"

#include "datasets/cross_view_dataset.h"
#include "datasets/folder_scan.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

class University1652 final : public CrossViewDataset {
 public:
  using CrossViewDataset::CrossViewDataset;
  std::string format() const override { return "university1652"; }

 protected:
  TrainLists scan_train() override {
    const fs::path root(opts_.root);
    require_split_dir((root / "train").string(), "University-1652");
    TrainLists t;
    t.drone = drone_items((root / "train/drone").string(), 0);
    t.satellite = satellite_items((root / "train/satellite").string());
    return t;
  }
  std::vector<EvalSet> scan_eval() override {
    const fs::path root(opts_.root);
    require_split_dir((root / "test").string(), "University-1652");
    EvalSet s;
    s.query_drone = drone_items((root / "test/query_drone").string(), 0);
    s.gallery_drone = drone_items((root / "test/gallery_drone").string(), 0);
    s.query_satellite = satellite_items((root / "test/query_satellite").string());
    s.gallery_satellite = satellite_items((root / "test/gallery_satellite").string());
    return {s};
  }
};

const Registration<DatasetFamily, University1652Options> kUniversity1652(kUniversity1652Schema,
                                                                         [](const University1652Options& o,
                                                                            BuildContext&) {
                                                                           return std::make_shared<University1652>(o);
                                                                         });

}  // namespace
}  // namespace dul
