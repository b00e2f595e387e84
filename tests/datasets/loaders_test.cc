#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include <torch/torch.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/config/loader.h"
#include "core/config/yaml_io.h"
#include "core/error.h"
#include "core/io/image_io.h"
#include "core/registry/build_context.h"
#include "datasets/batch_loader.h"
#include "datasets/cross_view_dataset.h"
#include "datasets/data_check.h"
#include "datasets/sample_reader.h"
#include "datasets/synthetic/world.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

std::shared_ptr<CrossViewDataset> make_dataset(const std::string& yaml) {
  ComponentConfig spec("dataset", "university1652");
  Field<ComponentConfig>::read(parse_yaml(yaml, "test.yaml"), spec, "data");
  BuildContext ctx;
  return build_component<DatasetFamily>(spec, ctx);
}

// One shared tiny world for the tests of this file.
const std::string& world(const std::string& format) {
  static std::map<std::string, std::string> roots;
  static std::vector<std::unique_ptr<test::TempDir>> keep;
  if (!roots.count(format)) {
    keep.push_back(std::make_unique<test::TempDir>());
    auto o = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
    o.format = format;
    synth::write_world(o, keep.back()->path());
    roots[format] = keep.back()->path();
  }
  return roots[format];
}

void write_jpeg(const std::string& path, int w = 32, int h = 32) {
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(10, 120, 200));
  write_image(path, img);
}

TEST(University1652, ReadsAGeneratedTree) {
  auto ds = make_dataset("type: university1652\nroot: " + world("university1652") + "\n");
  EXPECT_EQ(ds->train_drone().size(), 4u * 6u);
  EXPECT_EQ(ds->train_satellite().size(), 4u);
  ASSERT_EQ(ds->train_pairs().size(), ds->train_drone().size());
  for (const auto& p : ds->train_pairs())
    EXPECT_EQ(ds->train_drone()[p.drone].label, ds->train_satellite()[p.satellite].label);
  const auto& sets = ds->eval_sets();
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_EQ(sets[0].query_drone.size(), 3u * 6u);
  EXPECT_EQ(sets[0].gallery_drone.size(), 5u * 6u);
  EXPECT_EQ(sets[0].query_satellite.size(), 3u);
  EXPECT_EQ(sets[0].gallery_satellite.size(), 5u);
  // Labels are the integer values of the folder names, in sorted order.
  const auto& g = sets[0].gallery_satellite;
  for (size_t i = 0; i < g.size(); ++i) {
    EXPECT_EQ(g[i].label, std::stoll(g[i].place));
    if (i) EXPECT_LT(g[i - 1].label, g[i].label);
  }
}

TEST(University1652, ValPlacesHoldTrainingPlacesOutAsTheValidationSet) {
  auto ds = make_dataset("type: university1652\nroot: " + world("university1652") + "\nval_places: 2\n");
  ASSERT_EQ(ds->validation_sets().size(), 1u);
  const EvalSet& v = ds->validation_sets().front();
  EXPECT_EQ(v.name, "val");
  EXPECT_EQ(v.query_satellite.size(), 2u);
  EXPECT_EQ(v.gallery_satellite.size(), 2u);
  EXPECT_EQ(v.query_drone.size(), 2u * 6u);
  EXPECT_EQ(v.gallery_drone.size(), 2u * 6u);
  std::set<std::string> held;
  for (const auto& s : v.query_satellite) held.insert(s.place);
  EXPECT_EQ(ds->train_satellite().size(), 2u);
  EXPECT_EQ(ds->train_pairs().size(), 2u * 6u);
  for (const auto& d : ds->train_drone()) EXPECT_FALSE(held.count(d.place)) << d.place << " is trained on";
  EXPECT_TRUE(make_dataset("type: university1652\nroot: " + world("university1652") + "\n")->validation_sets().empty());
  try {
    make_dataset("type: university1652\nroot: " + world("university1652") + "\nval_places: 4\n")->train_pairs();
    FAIL() << "held every training place out";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("val_places: 4 of 4 training places"), std::string::npos) << e.what();
  }
}

// data.prompts_per_image: each image reads its own prompt, <place>/<image stem>.png under the
// altitude's folder; otherwise the place's <place>.png.
TEST(Sues200, PromptsPerImageLieInThePlacesFolder) {
  const std::string base = "type: sues200\nroot: " + world("sues200") + "\naltitudes: [150]\nprompts_root: /p\n";
  const DroneItem per_place = make_dataset(base)->train_drone().front();
  EXPECT_EQ(per_place.prompt, "/p/150/" + per_place.place + ".png");
  const DroneItem per_image = make_dataset(base + "prompts_per_image: true\n")->train_drone().front();
  EXPECT_EQ(per_image.prompt, "/p/150/" + per_image.place + "/" + fs::path(per_image.image).stem().string() + ".png");
}

TEST(Sues200, ReadsAGeneratedTreePerAltitude) {
  auto ds = make_dataset("type: sues200\nroot: " + world("sues200") + "\naltitudes: [150, 300]\n");
  const auto& sets = ds->eval_sets();
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_EQ(sets[0].name, "150");
  EXPECT_EQ(sets[1].name, "300");
  EXPECT_EQ(sets[0].gallery_satellite.size(), 6u);  // every scene, the training ones included
  EXPECT_EQ(sets[1].query_drone.front().altitude, 300);
  EXPECT_EQ(ds->train_drone().size(), 2u * 4u * 3u);  // 2 altitudes x 4 train scenes x 3 views
}

TEST(University1652, HandMadeTreeWithOddCases) {
  test::TempDir d;
  const fs::path r(d.path());
  for (int k = 1; k <= 55; ++k) write_jpeg((r / "train/drone/0000" / fmt::format("image-{:02d}.jpeg", k)).string());
  write_jpeg((r / "train/drone/0007/image-01.jpeg").string());
  fs::create_directories(r / "train/drone/0003");  // empty class folder: legal
  write_jpeg((r / "train/satellite/0000/0000.jpg").string());
  write_jpeg((r / "train/satellite/0007/0007.jpg").string());
  fs::create_directories(r / "train/google/0000");
  auto ds = make_dataset("root: " + d.path() + "\n");
  EXPECT_EQ(ds->train_drone().size(), 56u);
  EXPECT_EQ(ds->train_pairs().size(), 56u);

  // A place without a satellite: an error naming the folder, or a counted skip.
  write_jpeg((r / "train/drone/0009/image-01.jpeg").string());
  try {
    make_dataset("root: " + d.path() + "\n")->train_pairs();
    FAIL() << "accepted a place without a satellite";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find((r / "train/drone/0009").string() +
                                         ": place 0009 has drone images but no satellite"),
              std::string::npos)
        << e.what();
  }
  auto skip = make_dataset("root: " + d.path() + "\non_bad_sample: skip\n");
  EXPECT_EQ(skip->train_pairs().size(), 56u);
  EXPECT_EQ(skip->bad_samples().count(), 1);

  // A corrupt (truncated) JPEG: the reader names it, or skips and counts it.
  const std::string bad = (r / "train/drone/0007/image-01.jpeg").string();
  std::string bytes = test::read_text(bad);
  test::write_bytes(bad, bytes.substr(0, bytes.size() / 2));
  SampleReader strict(TransformOptions{}, BadSamplePolicy::Error, nullptr, false);
  const auto& items = ds->train_drone();
  const auto it = std::find_if(items.begin(), items.end(), [&](const DroneItem& x) { return x.image == bad; });
  ASSERT_NE(it, items.end());
  try {
    strict.drone(*it, 1, true);
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ": truncated JPEG"), std::string::npos) << e.what();
  }
  BadSampleLog log;
  SampleReader lenient(TransformOptions{}, BadSamplePolicy::Skip, &log, false);
  EXPECT_FALSE(lenient.drone(*it, 1, true).has_value());
  EXPECT_EQ(log.count(), 1);

  // A non-numeric class folder is skipped and named (the rest of the split is read).
  fs::create_directories(r / "train/drone/notes");
  auto with_stray = make_dataset("root: " + d.path() + "\n");
  EXPECT_THROW(with_stray->train_pairs(), FormatError);  // place 0009 still lacks its satellite
  bool named = false;
  for (const auto& m : with_stray->scan_issues().stray)
    named = named || m.find("train/drone/notes: not a place folder") != std::string::npos;
  EXPECT_TRUE(named);
}

TEST(DataCheck, CountsAndNamesAPlantedCorruptFile) {
  test::TempDir d;
  fs::copy(world("university1652"), d.path(), fs::copy_options::recursive);
  auto ds = make_dataset("root: " + d.path() + "\n");
  DataCheckOptions two;
  two.jobs = 2;
  DataCheckReport ok = check_dataset(*ds, two);
  EXPECT_TRUE(ok.errors.empty());
  ASSERT_GE(ok.rows.size(), 6u);
  EXPECT_EQ(ok.rows[0].images, 24);
  const std::string victim = ds->eval_sets()[0].gallery_satellite[1].image;
  test::write_bytes(victim, "not an image at all");
  auto ds2 = make_dataset("root: " + d.path() + "\n");
  DataCheckReport bad = check_dataset(*ds2, two);
  ASSERT_EQ(bad.errors.size(), 1u);
  EXPECT_NE(bad.errors[0].find(victim), std::string::npos) << bad.errors[0];
}

// What `dul train` runs before step 1: one bad training image stops it there, naming the file
// (or, with on_bad_sample: skip, is counted); the test split is not its business.
TEST(DataCheck, TrainingFilesBeforeTheFirstStep) {
  test::TempDir d;
  fs::copy(world("university1652"), d.path(), fs::copy_options::recursive);
  auto clean = make_dataset("root: " + d.path() + "\n");
  EXPECT_EQ(check_training_files(*clean, 2), 0);
  test::write_bytes(clean->eval_sets()[0].gallery_satellite[0].image, "broken");  // test split: not checked here
  const std::string victim = clean->train_drone()[3].image;
  test::write_bytes(victim, std::string("\xff\xd8\xff\xe0 truncated jpeg", 20));
  auto strict = make_dataset("root: " + d.path() + "\n");
  try {
    check_training_files(*strict, 2);
    FAIL() << "expected FormatError";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(victim), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1 of "), std::string::npos) << e.what();
  }
  auto lenient = make_dataset("root: " + d.path() + "\non_bad_sample: skip\n");
  EXPECT_EQ(check_training_files(*lenient, 2), 1);
}

// Draws a white square at (x, y) in both an image and its prior; after any transform they must
// still coincide.
TEST(Transforms, ImageAndPriorsStayAligned) {
  test::TempDir d;
  const fs::path r(d.path());
  cv::Mat img(64, 64, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::rectangle(img, cv::Rect(8, 12, 6, 6), cv::Scalar(255, 255, 255), cv::FILLED);
  cv::Mat edge(64, 64, CV_8U, cv::Scalar(0));
  cv::rectangle(edge, cv::Rect(8, 12, 6, 6), cv::Scalar(255), cv::FILLED);
  cv::Mat depth(64, 64, CV_16U, cv::Scalar(0));
  cv::rectangle(depth, cv::Rect(8, 12, 6, 6), cv::Scalar(65535), cv::FILLED);
  write_image((r / "img.png").string(), img);
  write_image((r / "img.edge.png").string(), edge);
  write_image((r / "img.depth.png").string(), depth);
  DroneItem item;
  item.image = (r / "img.png").string();
  item.priors = {(r / "img.edge.png").string(), "", (r / "img.depth.png").string()};
  TransformOptions t;
  t.drone.size = 64;  // no resize: crops, flips and rotations must align pixel for pixel
  t.drone.crop_pad = 6;
  t.drone.hflip = 0.5;
  t.drone.rot90 = 0.5;
  t.drone.interpolation = Interp::Nearest;
  SampleReader reader(t, BadSamplePolicy::Error, nullptr, false);
  std::set<std::string> seen;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    DroneSample s = *reader.drone(item, seed, true);
    torch::Tensor bright = s.image[0] > 0;  // normalised [-1, 1]: white is +1
    EXPECT_TRUE(torch::equal(bright, s.priors[0] > 0.5)) << seed;
    EXPECT_TRUE(torch::equal(bright, s.priors[2] > 0.5)) << seed;
    EXPECT_EQ(s.prior_mask[1].item<float>(), 0.0f);  // the semantic prior is missing: masked
    EXPECT_EQ(s.prior_mask[0].item<float>(), 1.0f);
    auto nz = torch::nonzero(bright);
    if (nz.size(0))
      seen.insert(std::to_string(nz[0][0].item<int64_t>()) + "," + std::to_string(nz[0][1].item<int64_t>()));
  }
  EXPECT_GT(seen.size(), 4u);  // the transforms really moved the square around
  // A prior of the wrong size is an error naming it.
  write_image((r / "img.edge.png").string(), cv::Mat(32, 32, CV_8U, cv::Scalar(0)));
  try {
    reader.drone(item, 0, true);
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find((r / "img.edge.png").string() + ": prior is 32x32 but its image"),
              std::string::npos);
  }
}

// With prompt_follows_satellite a training pair's prompt turns with its satellite: a prompt that
// is the satellite image itself comes out equal to it under every flip and rotation.
TEST(Transforms, PromptFollowsItsSatellite) {
  test::TempDir d;
  const fs::path r(d.path());
  cv::Mat img(32, 32, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::rectangle(img, cv::Rect(3, 5, 4, 7), cv::Scalar(255, 255, 255), cv::FILLED);
  write_image((r / "sat.png").string(), img);
  DroneItem drone;
  drone.image = (r / "sat.png").string();
  drone.prompt = (r / "sat.png").string();
  SatelliteItem sat;
  sat.image = (r / "sat.png").string();
  TransformOptions t;
  for (ViewTransformOptions* v : {&t.drone, &t.satellite, &t.prompt}) {
    v->size = 32;
    v->interpolation = Interp::Nearest;
  }
  t.satellite.hflip = 0.5;
  t.satellite.rot90 = 0.75;
  auto differing = [&](bool follows) {
    t.prompt_follows_satellite = follows;
    SampleReader reader(t, BadSamplePolicy::Error, nullptr, true);
    int n = 0;
    for (uint64_t seed = 0; seed < 24; ++seed) {
      const TrainSample s = *reader.pair(drone, sat, seed, true);
      n += torch::equal(s.drone.prompt, s.satellite.image) ? 0 : 1;
    }
    return n;
  };
  EXPECT_EQ(differing(true), 0);
  EXPECT_GT(differing(false), 10);  // the satellite really turned, and the prompt did not
}

// With drone_mirrors_with_satellite the UAV image (and its priors) is mirrored exactly when the
// satellite is, and never turned: a satellite turn is a turn of the world, which the view does
// not see.
TEST(Transforms, DroneMirrorsWithItsSatellite) {
  test::TempDir d;
  const fs::path r(d.path());
  cv::Mat img(32, 32, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::rectangle(img, cv::Rect(3, 5, 4, 7), cv::Scalar(255, 255, 255), cv::FILLED);
  cv::Mat edge(32, 32, CV_8U, cv::Scalar(0));
  cv::rectangle(edge, cv::Rect(3, 5, 4, 7), cv::Scalar(255), cv::FILLED);
  write_image((r / "img.png").string(), img);
  write_image((r / "img.edge.png").string(), edge);
  DroneItem drone;
  drone.image = (r / "img.png").string();
  drone.priors = {(r / "img.edge.png").string(), "", ""};
  SatelliteItem sat;
  sat.image = (r / "img.png").string();
  TransformOptions t;
  for (ViewTransformOptions* v : {&t.drone, &t.satellite}) {
    v->size = 32;
    v->interpolation = Interp::Nearest;
  }
  t.drone.hflip = 0.5;  // unused once the drone follows the satellite
  t.satellite.hflip = 0.5;
  t.satellite.rot90 = 0.75;
  t.drone_mirrors_with_satellite = true;
  SampleReader reader(t, BadSamplePolicy::Error, nullptr, false);
  const torch::Tensor upright = reader.drone(drone, 0, false)->image;
  const torch::Tensor mirrored = upright.flip({2});
  int flips = 0, turns = 0;
  for (uint64_t seed = 0; seed < 32; ++seed) {
    const TrainSample s = *reader.pair(drone, sat, seed, true);
    // The satellite image is the UAV image here, so its own flip is visible against its turn:
    // turning the mirrored image back by each quarter finds which flip it took.
    bool sat_flipped = false;
    for (int q = 0; q < 4; ++q) sat_flipped |= torch::equal(torch::rot90(s.satellite.image, q, {1, 2}), mirrored);
    const bool drone_flipped = torch::equal(s.drone.image, mirrored);
    EXPECT_TRUE(drone_flipped || torch::equal(s.drone.image, upright)) << seed;  // never turned
    EXPECT_EQ(drone_flipped, sat_flipped) << seed;
    EXPECT_TRUE(torch::equal(s.drone.priors[0] > 0.5, s.drone.image[0] > 0)) << seed;  // the priors with it
    flips += drone_flipped;
    turns += !torch::equal(s.satellite.image, upright) && !torch::equal(s.satellite.image, mirrored);
  }
  EXPECT_GT(flips, 8);  // the draws really flipped and turned
  EXPECT_GT(turns, 8);
}

TEST(BatchLoader, SameBatchesForAnyWorkerCountAndExactResume) {
  auto make = [](const std::vector<size_t>& idx, int64_t epoch) {
    std::vector<int64_t> out;
    for (size_t i : idx) out.push_back(static_cast<int64_t>(derive_seed(7, static_cast<uint64_t>(epoch), i) % 1000));
    return out;
  };
  auto run = [&](int workers, int64_t start) {
    LoaderOptions o;
    o.batch_size = 4;
    o.workers = workers;
    o.prefetch = 2;
    BatchLoader<std::vector<int64_t>> loader(23, o, 42, make);
    std::vector<std::vector<int64_t>> all;
    loader.start_epoch(3, start);
    while (auto b = loader.next()) all.push_back(*b);
    return all;
  };
  const auto one = run(1, 0), three = run(3, 0), resumed = run(2, 2);
  EXPECT_EQ(one.size(), 5u);  // 23 // 4 with drop_last
  EXPECT_EQ(one, three);
  ASSERT_EQ(resumed.size(), 3u);
  EXPECT_EQ(resumed[0], one[2]);
  // Two ranks split one epoch into disjoint halves (up to the padding).
  auto r0 = epoch_order(10, 1, 0, true, 0, 2), r1 = epoch_order(10, 1, 0, true, 1, 2);
  std::set<size_t> u(r0.begin(), r0.end());
  u.insert(r1.begin(), r1.end());
  EXPECT_EQ(u.size(), 10u);
  EXPECT_EQ(r0.size(), 5u);
}

TEST(BatchLoader, RethrowsAWorkersError) {
  LoaderOptions o;
  o.batch_size = 2;
  BatchLoader<int> loader(8, o, 0, [](const std::vector<size_t>& idx, int64_t) -> int {
    if (idx[0] == 5 || idx[1] == 5) throw FormatError("sample 5 is bad");
    return 1;
  });
  loader.start_epoch(0);
  EXPECT_THROW(
      {
        while (loader.next()) {
        }
      },
      FormatError);
}

}  // namespace
}  // namespace dul
