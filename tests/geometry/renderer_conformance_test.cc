// Every renderer the sources register, built from its defaults, on one place of the synthetic
// world with what a known-pose run gives it (the images, their cameras as a COLMAP model, metric
// depth maps): what any stage 1 must give. A square BGR prompt of the configured size, a sidecar
// that names the path taken, the same prompt from the same input, and a missing image named.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>

#include <opencv2/core.hpp>

#include "core/config/loader.h"
#include "core/error.h"
#include "core/registry/build_context.h"
#include "datasets/synthetic/world.h"
#include "geometry/renderer.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

// One training place of a fresh tiny world: its images, known poses and depth maps.
RenderInput a_place(const test::TempDir& d) {
  auto o = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
  synth::write_world(o, d.file("world"));
  fs::path place;
  for (const auto& e : fs::directory_iterator(d.file("world") + "/train/drone"))
    if (place.empty() || e.path() < place) place = e.path();
  RenderInput in;
  for (const auto& e : fs::directory_iterator(place)) in.images.push_back(e.path().string());
  std::sort(in.images.begin(), in.images.end());
  const fs::path truth = fs::path(d.file("world")) / "synthetic" / place.filename();
  in.poses_dir = (truth / "sparse").string();
  for (const auto& img : in.images)
    in.depth_maps.push_back((truth / "depth" / (fs::path(img).stem().string() + ".png")).string());
  in.depth_png_scale_m = 0.01;
  return in;
}

TEST(RendererConformance, EveryRegisteredRendererMakesASquarePromptAndNamesItsPath) {
  const std::set<std::string> names = test::registrations_in_sources().at("renderer");
  ASSERT_GE(names.size(), 2u);
  test::TempDir d;
  RenderInput in = a_place(d);
  ASSERT_GE(in.images.size(), 3u);
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    BuildContext ctx;
    auto renderer = build_component<RendererFamily>(ComponentConfig("renderer", name), ctx);
    in.work_dir = d.file("work-" + name);
    const RenderResult r = renderer->render(in);
    ASSERT_FALSE(r.image.empty());
    EXPECT_EQ(r.image.type(), CV_8UC3);
    EXPECT_EQ(r.image.rows, r.image.cols);
    ASSERT_TRUE(r.sidecar.is_object());
    ASSERT_TRUE(r.sidecar.contains("path")) << r.sidecar.dump();
    EXPECT_TRUE(r.sidecar.at("path").is_string());
    cv::Scalar mean, sd;
    cv::meanStdDev(r.image, mean, sd);
    EXPECT_GT(sd[0] + sd[1] + sd[2], 1.0) << "a prompt of one colour";

    in.work_dir = d.file("work-again-" + name);
    const RenderResult again = renderer->render(in);
    ASSERT_EQ(again.image.size(), r.image.size());
    EXPECT_EQ(cv::norm(again.image, r.image, cv::NORM_INF), 0.0) << "the same input rendered differently";

    RenderInput missing = in;
    missing.images.front() = d.file("no-such-view.jpg");
    missing.work_dir = d.file("work-missing-" + name);
    try {
      renderer->render(missing);
      ADD_FAILURE() << "a missing image was not an error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("no-such-view.jpg"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace dul
