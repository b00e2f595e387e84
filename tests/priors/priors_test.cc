#include <gtest/gtest.h>

#include <filesystem>

#include <torch/script.h>
#include <torch/torch.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/config/loader.h"
#include "core/config/yaml_io.h"
#include "core/error.h"
#include "core/formats/npy.h"
#include "core/io/image_io.h"
#include "core/registry/build_context.h"
#include "datasets/synthetic/world.h"
#include "experiments/priors_run.h"
#include "experiments/render_dataset.h"
#include "priors/prior_source.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

std::shared_ptr<PriorSource> source(const std::string& yaml, int kind) {
  ComponentConfig spec("prior", "none", true);
  Field<ComponentConfig>::read(parse_yaml(yaml, "test.yaml"), spec, "priors.x");
  BuildContext ctx;
  ctx.provide(PriorKindWanted{kind});
  return build_component<PriorFamily>(spec, ctx);
}

PriorsConfig config(const std::string& yaml) {
  return parse_options<PriorsConfig>(parse_yaml(yaml, "test.yaml"), "priors");
}

cv::Mat gradient_image(int w, int h) {
  cv::Mat img(h, w, CV_8UC3);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
      img.at<cv::Vec3b>(r, c) = cv::Vec3b(static_cast<uint8_t>(c * 255 / w), 100, static_cast<uint8_t>(r * 255 / h));
  return img;
}

TEST(Priors, CannyFindsTheEdgesOfASquare) {
  cv::Mat img(64, 64, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::rectangle(img, cv::Rect(16, 16, 32, 32), cv::Scalar(255, 255, 255), cv::FILLED);
  auto canny = source("type: canny\nlow: 50\nhigh: 150\n", kPriorEdge);
  PriorInput in{"square.png", "square.png", img, "", "", 0};
  const cv::Mat e = canny->compute(in)->map;
  EXPECT_EQ(e.type(), CV_8U);
  int on_border = 0, elsewhere = 0;
  for (int r = 0; r < 64; ++r)
    for (int c = 0; c < 64; ++c) {
      if (!e.at<uint8_t>(r, c)) continue;
      const bool near =
          (std::abs(r - 16) <= 2 || std::abs(r - 47) <= 2 || std::abs(c - 16) <= 2 || std::abs(c - 47) <= 2) &&
          r >= 13 && r <= 50 && c >= 13 && c <= 50;
      (near ? on_border : elsewhere)++;
    }
  EXPECT_GT(on_border, 100);
  EXPECT_EQ(elsewhere, 0);
  // Automatic thresholds work too, and Canny cannot make depth.
  EXPECT_GT(cv::countNonZero(source("type: canny\n", kPriorEdge)->compute(in)->map), 100);
  EXPECT_THROW(source("type: canny\n", kPriorDepth), ConfigError);
}

TEST(Priors, TorchScriptModelsRunEndToEnd) {
  test::TempDir d;
  torch::jit::Module depth("depth");
  depth.define(R"(
    def forward(self, x):
        return x.mean(1)
  )");
  depth.save(d.file("depth.pt"));
  torch::jit::Module seg("seg");
  seg.define(R"(
    def forward(self, x):
        return x
  )");
  seg.save(d.file("seg.pt"));
  write_image(d.file("in/a.png"), gradient_image(40, 30));
  write_image(d.file("in/sub/b.png"), gradient_image(28, 28));
  const PriorsConfig cfg =
      config("edge: none\nsemantic: {type: torchscript, model: " + d.file("seg.pt") +
             ", mean: [0, 0, 0], std: [1, 1, 1]}\ndepth: {type: torchscript, model: " + d.file("depth.pt") +
             ", space: depth}\n");
  PriorsRunOptions o;
  o.out = d.file("out");
  const PriorsSummary s = run_priors(folder_prior_jobs(d.file("in")), cfg, o);
  ASSERT_EQ(s.failed, 0) << (s.errors.empty() ? "" : s.errors[0]);
  EXPECT_EQ(s.written[kPriorDepth], 2);
  const cv::Mat dep = read_image(d.file("out/a.depth.png"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(dep.type(), CV_16U);
  EXPECT_EQ(dep.size(), cv::Size(40, 30));  // back at the image's size
  double lo, hi;
  cv::minMaxLoc(dep, &lo, &hi);
  EXPECT_EQ(lo, 1);
  EXPECT_EQ(hi, 65535);
  EXPECT_NE(test::read_text(d.file("out/a.depth.json")).find("\"space\": \"depth\""), std::string::npos);
  const cv::Mat ids = read_image(d.file("out/sub/b.semantic.png"), cv::IMREAD_UNCHANGED);
  cv::minMaxLoc(ids, &lo, &hi);
  EXPECT_GE(lo, 1);  // argmax over the three input channels, + 1
  EXPECT_LE(hi, 3);
  EXPECT_THROW(config("depth: {type: torchscript}\n"), ConfigError);  // a model file is required
}

// The automatic-mask contract of SAM and SAM 2 exports (docs/priors.md): mask logits [N, H, W],
// here at half the image's size, overlapping and duplicated as a grid of point prompts gives them.
TEST(Priors, InstanceMaskLogitsBecomeAnIdMapSmallestOnTop) {
  test::TempDir d;
  torch::jit::Module sam("sam");
  sam.define(R"(
    def forward(self, x):
        h = x.size(2) // 2
        w = x.size(3) // 2
        left = torch.full([h, w], -4.0)
        left[:, : w // 2] = 4.0
        small = torch.full([h, w], -4.0)
        small[2:6, 2:6] = 4.0
        return torch.stack([left, small, left.clone()])
  )");
  sam.save(d.file("sam.pt"));
  auto seg = source("type: torchscript\nmodel: " + d.file("sam.pt") + "\nsemantic_output: instances\n", kPriorSemantic);
  const cv::Mat img = gradient_image(32, 24);
  PriorInput in{"a.png", "a.png", img, "", "", 0};
  const auto out = seg->compute(in);
  const cv::Mat& ids = out->map;
  ASSERT_EQ(ids.size(), cv::Size(32, 24));
  const int small = ids.at<uint8_t>(8, 8), left = ids.at<uint8_t>(20, 4), right = ids.at<uint8_t>(12, 28);
  EXPECT_EQ(right, 0);     // no mask: no region
  EXPECT_GE(left, 1);      // the larger mask (painted first, its duplicate over it)
  EXPECT_GT(small, left);  // the smaller one stays on top
  EXPECT_EQ(out->meta["regions"].get<int>(), 3);
}

TEST(Priors, ImportReadsPngAndNpyAndChecksSizes) {
  test::TempDir d;
  write_image(d.file("img/x/a.jpg"), gradient_image(8, 6));
  cv::Mat other = gradient_image(8, 6);
  other.at<cv::Vec3b>(0, 0) = cv::Vec3b(255, 255, 255);  // not identical to a, so not linked to it
  write_image(d.file("img/x/b.jpg"), other);
  cv::Mat edge(6, 8, CV_8U, cv::Scalar(0));
  edge.at<uint8_t>(2, 3) = 200;
  write_image(d.file("ext/x/a.edge.png"), edge);
  std::vector<float> depth(48);
  for (int i = 0; i < 48; ++i) depth[static_cast<size_t>(i)] = 1.0f + i;
  write_npy_f32(d.file("ext/x/a.depth.npy"), depth.data(), {6, 8});
  const PriorsConfig cfg =
      config("edge: {type: import, root: " + d.file("ext") +
             "}\nsemantic: none\ndepth: {type: import, root: " + d.file("ext") + ", space: depth}\n");
  PriorsRunOptions o;
  o.out = d.file("out");
  const PriorsSummary s = run_priors(folder_prior_jobs(d.file("img")), cfg, o);
  EXPECT_EQ(s.failed, 0) << (s.errors.empty() ? "" : s.errors[0]);
  EXPECT_EQ(s.written[kPriorEdge], 1);
  EXPECT_EQ(s.unavailable[kPriorEdge], 1);  // b has none: recorded, and masked by the loader
  EXPECT_EQ(read_image(d.file("out/x/a.edge.png"), cv::IMREAD_UNCHANGED).at<uint8_t>(2, 3), 255);
  const cv::Mat dep = read_image(d.file("out/x/a.depth.png"), cv::IMREAD_UNCHANGED);
  EXPECT_LT(dep.at<uint16_t>(0, 0), dep.at<uint16_t>(5, 7));
  EXPECT_TRUE(fs::exists(d.file("out/x/b.edge.none")));
  // A prior of another size is an error naming it.
  write_image(d.file("ext/x/b.edge.png"), cv::Mat(3, 3, CV_8U, cv::Scalar(0)));
  auto imp = source("type: import\nroot: " + d.file("ext") + "\n", kPriorEdge);
  PriorInput in{d.file("img/x/b.jpg"), "x/b.jpg", gradient_image(8, 6), "", "", 0};
  try {
    imp->compute(in);
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(d.file("ext/x/b.edge.png") + ": prior is 3x3"), std::string::npos) << e.what();
  }
}

TEST(Priors, ResumeSkipsFinishedImagesAndACorruptImageIsNamed) {
  test::TempDir d;
  for (int k = 0; k < 4; ++k) write_image(d.file("in/" + std::to_string(k) + ".png"), gradient_image(20, 20));
  const PriorsConfig cfg = config("edge: canny\nsemantic: segment_classical\ndepth: none\n");
  PriorsRunOptions o;
  o.out = d.file("out");
  // Identical images are computed once and linked.
  PriorsSummary s = run_priors(folder_prior_jobs(d.file("in")), cfg, o);
  EXPECT_EQ(s.computed, 1);
  EXPECT_EQ(s.linked, 3);
  s = run_priors(folder_prior_jobs(d.file("in")), cfg, o);
  EXPECT_EQ(s.computed, 0);
  EXPECT_EQ(s.skipped, 4);
  test::write_bytes(d.file("in/bad.png"), "\x89PNG\r\n\x1a\n-- not really");
  s = run_priors(folder_prior_jobs(d.file("in")), cfg, o);
  ASSERT_EQ(s.failed, 1);
  EXPECT_NE(s.errors[0].find(d.file("in/bad.png")), std::string::npos) << s.errors[0];
}

TEST(Priors, OutputsStayInsideTheOutputRootWhenInputsAreLinks) {
  test::TempDir d;
  write_image(d.file("real/a.png"), gradient_image(16, 16));
  fs::create_directories(d.file("in"));
  fs::create_symlink(d.file("real/a.png"), d.file("in/a.png"));
  PriorsRunOptions o;
  o.out = d.file("out");
  run_priors(folder_prior_jobs(d.file("in")), config("edge: canny\nsemantic: none\n"), o);
  EXPECT_TRUE(fs::exists(d.file("out/a.edge.png")));
  EXPECT_FALSE(fs::exists(d.file("real/a.edge.png")));
}

TEST(Priors, ClassicalSegmentationFindsRegionsInRealImages) {
  const std::string shared = test::shared_dir();
  if (shared.empty()) GTEST_SKIP() << "../shared/data not present";
  auto seg = source("type: segment_classical\n", kPriorSemantic);
  for (const char* name : {"00.jpg", "05.jpg"}) {
    const std::string path = shared + "/data/university1652-4k-sample/01/" + name;
    PriorInput in{path, name, read_image(path, cv::IMREAD_COLOR), "", "", 0};
    const PriorMap m = *seg->compute(in);
    EXPECT_EQ(m.map.size(), in.bgr.size());
    EXPECT_GT(m.meta["regions"].get<int>(), 1) << path;
  }
}

TEST(Priors, GroundTruthAndGeometrySourcesOnASyntheticWorld) {
  test::TempDir d;
  auto w = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
  w.train_places = 1;
  w.test_places = 1;
  w.distractor_places = 0;
  synth::write_world(w, d.file("world"));
  ConfigNode dn = parse_yaml("type: university1652\nroot: " + d.file("world") + "\n", "t");
  ComponentConfig data("dataset", "university1652");
  Field<ComponentConfig>::read(dn, data, "data");
  // Stage 1 keeps its geometry; the geometry source projects it back into the views.
  RenderDatasetOptions ro;
  ro.out = d.file("prompts");
  ro.keep_geometry = true;
  ComponentConfig renderer("renderer", "ortho_layered");
  Field<ComponentConfig>::read(parse_yaml("type: ortho_layered\n", "t"), renderer, "render");
  ASSERT_EQ(render_dataset(data, renderer, ro).failed, 0);
  const PriorsConfig cfg = config(
      "edge: none\nsemantic: ground_truth\ndepth: {type: geometry, work_root: " + d.file("prompts/.work") + "}\n");
  PriorsRunOptions o;
  o.out = d.file("priors");
  const PriorsSummary s = run_priors(dataset_prior_jobs(data), cfg, o);
  EXPECT_EQ(s.failed, 0);
  EXPECT_EQ(s.written[kPriorSemantic], 12);
  EXPECT_EQ(s.written[kPriorDepth], 12);
  const cv::Mat dep = read_image(d.file("priors/train/drone/") + synth::world_ids(w).train[0] + "/image-01.depth.png",
                                 cv::IMREAD_UNCHANGED);
  EXPECT_GT(cv::countNonZero(dep), dep.rows * dep.cols / 2);
}

}  // namespace
}  // namespace dul
