// SUES-200 in the official split layout (produced by its split script; see docs/datasets.md):
//   Training/<h>/{drone,satellite}/<train ids>/
//   Testing/<h>/{query_drone,query_satellite}/<test ids>/
//   Testing/<h>/{gallery_drone,gallery_satellite}/<all 200 ids>/
// Training pairs pool the selected altitudes; evaluation is one set per altitude.
#include <filesystem>
#include "datasets/sues200_options.h"

#include "datasets/cross_view_dataset.h"
#include "datasets/folder_scan.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

class Sues200 final : public CrossViewDataset {
 public:
  Sues200(const Sues200Options& o) : CrossViewDataset(o), altitudes_(o.altitudes) {}
  std::string format() const override { return "sues200"; }

 protected:
  TrainLists scan_train() override {
    TrainLists t;
    require_split_dir((fs::path(opts_.root) / "Training").string(), "SUES-200 split");
    for (int h : altitudes_) {
      const fs::path dir = fs::path(opts_.root) / "Training" / std::to_string(h);
      require_dir(dir.string(), "SUES-200 split");
      auto d = drone_items((dir / "drone").string(), h);
      t.drone.insert(t.drone.end(), d.begin(), d.end());
      if (t.satellite.empty())
        t.satellite = satellite_items((dir / "satellite").string());  // the same at every altitude
    }
    return t;
  }
  std::vector<EvalSet> scan_eval() override {
    std::vector<EvalSet> sets;
    require_split_dir((fs::path(opts_.root) / "Testing").string(), "SUES-200 split");
    for (int h : altitudes_) {
      const fs::path dir = fs::path(opts_.root) / "Testing" / std::to_string(h);
      require_dir(dir.string(), "SUES-200 split");
      EvalSet s;
      s.name = std::to_string(h);
      s.query_drone = drone_items((dir / "query_drone").string(), h);
      s.gallery_drone = drone_items((dir / "gallery_drone").string(), h);
      s.query_satellite = satellite_items((dir / "query_satellite").string());
      s.gallery_satellite = satellite_items((dir / "gallery_satellite").string());
      sets.push_back(std::move(s));
    }
    return sets;
  }

 private:
  std::vector<int> altitudes_;
};

const Registration<DatasetFamily, Sues200Options> kSues200(kSues200Schema, [](const Sues200Options& o, BuildContext&) {
  return std::make_shared<Sues200>(o);
});

}  // namespace
}  // namespace dul
