// Every dataset the sources register, on the synthetic world written in its layout (the world's
// `format` is the dataset's name, so a new dataset plugin is asked for its layout here): what any
// benchmark reader must give. Training pairs join a drone image to its own place's satellite;
// every listed file exists; each evaluation set's drone queries find their place in the
// satellite gallery and the reverse; held-out validation places leave training; `dul data
// check` finds nothing wrong.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>

#include "core/config/loader.h"
#include "core/config/yaml_io.h"
#include "core/registry/build_context.h"
#include "datasets/cross_view_dataset.h"
#include "datasets/data_check.h"
#include "datasets/synthetic/world.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

std::shared_ptr<CrossViewDataset> make(const std::string& name, const std::string& root,
                                       const std::string& extra = "") {
  ComponentConfig spec("dataset", name);
  Field<ComponentConfig>::read(parse_yaml("type: " + name + "\nroot: " + root + "\n" + extra, "test.yaml"), spec,
                               "data");
  BuildContext ctx;
  return build_component<DatasetFamily>(spec, ctx);
}

std::string path_of(const std::string& root, const std::string& image) {
  return fs::path(image).is_absolute() ? image : (fs::path(root) / image).string();
}

TEST(DatasetConformance, EveryRegisteredDatasetReadsTheWorldInItsLayout) {
  const std::set<std::string> names = test::registrations_in_sources().at("dataset");
  ASSERT_GE(names.size(), 2u);
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    test::TempDir d;
    auto o = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
    o.format = name;  // a dataset the world cannot write fails here, naming it
    synth::write_world(o, d.path());
    auto ds = make(name, d.path());
    EXPECT_EQ(ds->format(), name);

    const auto& drone = ds->train_drone();
    const auto& sat = ds->train_satellite();
    ASSERT_FALSE(ds->train_pairs().empty());
    for (const auto& p : ds->train_pairs()) {
      EXPECT_EQ(drone[p.drone].label, sat[p.satellite].label);
      EXPECT_EQ(drone[p.drone].place, sat[p.satellite].place);
    }
    for (const auto& x : drone) EXPECT_TRUE(fs::exists(path_of(d.path(), x.image))) << x.image;
    for (const auto& x : sat) EXPECT_TRUE(fs::exists(path_of(d.path(), x.image))) << x.image;

    ASSERT_FALSE(ds->eval_sets().empty());
    std::set<int64_t> train_labels;
    for (const auto& x : sat) train_labels.insert(x.label);
    for (const EvalSet& s : ds->eval_sets()) {
      SCOPED_TRACE("set '" + s.name + "'");
      ASSERT_FALSE(s.query_drone.empty());
      ASSERT_FALSE(s.gallery_satellite.empty());
      std::set<int64_t> gallery_sat, gallery_drone;
      for (const auto& x : s.gallery_satellite) gallery_sat.insert(x.label);
      for (const auto& x : s.gallery_drone) gallery_drone.insert(x.label);
      for (const auto& x : s.query_drone) {
        EXPECT_TRUE(gallery_sat.count(x.label)) << x.image;
        EXPECT_FALSE(train_labels.count(x.label)) << x.image << ": a test place among the training places";
      }
      for (const auto& x : s.query_satellite) EXPECT_TRUE(gallery_drone.count(x.label)) << x.image;
    }

    // One training place held out: it leaves the training lists for the validation set.
    auto held = make(name, d.path(), "val_places: 1\n");
    ASSERT_EQ(held->validation_sets().size(), 1u);
    const EvalSet& val = held->validation_sets().front();
    ASSERT_FALSE(val.query_drone.empty());
    std::set<int64_t> still_training;
    for (const auto& x : held->train_satellite()) still_training.insert(x.label);
    for (const auto& x : val.query_drone) EXPECT_FALSE(still_training.count(x.label)) << x.image;
    EXPECT_LT(held->train_pairs().size(), ds->train_pairs().size());

    DataCheckOptions co;
    co.progress = false;
    co.jobs = 2;
    const DataCheckReport report = check_dataset(*ds, co);
    EXPECT_TRUE(report.errors.empty()) << format_report(report);
    EXPECT_GT(report.files_checked, 0);
  }
}

}  // namespace
}  // namespace dul
