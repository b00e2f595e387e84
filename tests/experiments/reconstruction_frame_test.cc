// Stage 1 in the benchmarks' condition (docs/stage1.md, "The reconstruction's frame"): the
// world's flights start at their own heading and altitude, the known cameras reach stage 1 as a
// reconstruction gives them, and the flight logs can turn the result north-up.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "core/config/component.h"
#include "core/config/loader.h"
#include "core/config/yaml_io.h"
#include "core/formats/colmap_model.h"
#include "core/registry/build_context.h"
#include "datasets/cross_view_dataset.h"
#include "datasets/synthetic/simulated_reconstruction.h"
#include "datasets/synthetic/world.h"
#include "experiments/render_dataset.h"
#include "geometry/frame_vs_truth.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

synth::SynthOptions frame_free_world() {
  auto o = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
  o.random_heading = true;
  o.altitude_jitter = 0.1;
  o.flight_log_compass_error_deg = 5;
  return o;
}

RenderDatasetSummary render(const std::string& root, const std::string& out, GeometrySource source,
                            bool flight_log = false, const std::string& extra = "") {
  ComponentConfig data("dataset", "university1652");
  Field<ComponentConfig>::read(parse_yaml("type: university1652\nroot: " + root + "\n", "t"), data, "data");
  ComponentConfig renderer("renderer", "ortho_layered");
  Field<ComponentConfig>::read(
      parse_yaml(
          std::string(
              "type: ortho_layered\nassumed_altitude_m: 97.5\nfinish: {output_size: 64}\nheading_from_flight_log: ") +
              (flight_log ? "true" : "false") + "\n" + extra,
          "t"),
      renderer, "render");
  RenderDatasetOptions ro;
  ro.out = out;
  ro.source = source;
  ro.jobs = 2;
  return render_dataset(data, renderer, ro);
}

double turn_of(const nlohmann::json& f) {
  return std::abs(std::remainder(f.at("frame").at("turn_deg").get<double>(), 360.0));
}

TEST(ReconstructionFrame, OrbitsStartAtTheirOwnHeadingAndAltitude) {
  const auto o = frame_free_world();
  std::set<long> headings, altitudes;
  for (const char* id : {"0001", "0002", "0003", "0004"}) {
    const synth::PlaceFlight f = synth::place_flight(o, synth::place_seed(o.seed, id));
    headings.insert(std::lround(f.heading * 1000));
    altitudes.insert(std::lround(f.altitude_factor * 1000));
    EXPECT_GT(f.altitude_factor, 0.6);
    EXPECT_LT(f.altitude_factor, 1.6);
  }
  EXPECT_EQ(headings.size(), 4u);
  EXPECT_EQ(altitudes.size(), 4u);
  auto fixed = o;
  fixed.random_heading = false;
  fixed.altitude_jitter = 0;
  const synth::PlaceFlight f = synth::place_flight(fixed, 12345);
  EXPECT_EQ(f.heading, 0);
  EXPECT_EQ(f.altitude_factor, 1);
}

TEST(ReconstructionFrame, SimulatedModelKeepsTheCamerasUpToASimilarityAndTheConfiguredError) {
  const auto o = frame_free_world();
  test::TempDir dir;
  synth::write_world(o, dir.path());
  const auto ids = synth::world_ids(o);
  const colmap::Model truth = colmap::read_model(dir.file("synthetic/" + ids.train.front() + "/sparse"));
  synth::ReconstructionSimOptions exact;
  exact.rotation_sigma_deg = 0;
  exact.center_sigma = 0;
  const auto sim = synth::simulate_reconstruction(truth, exact, 7);
  EXPECT_NE(sim.scale, 1.0);
  nlohmann::json side;  // a plane through the model's origin, its u axis along the model's x
  side["plane"] = {{"u", {1, 0, 0}}, {"normal", {0, 0, 1}}, {"origin_model", {0, 0, 0}}};
  side["scale_to_m"] = 1.0;
  side["center_uv_m"] = {0, 0};
  const FrameVsTruth f = frame_vs_truth(side, sim.model, truth, {0, 0});
  EXPECT_NEAR(f.center_error_rel, 0, 1e-9);
  EXPECT_NEAR(f.rotation_error_deg, 0, 1e-4);
  EXPECT_NEAR(f.scale, 1 / sim.scale, 1e-9 / sim.scale);
  // The same seed gives the same frame; another seed another one.
  EXPECT_EQ(synth::simulate_reconstruction(truth, exact, 7).model.images.begin()->second.q,
            sim.model.images.begin()->second.q);
  EXPECT_NE(synth::simulate_reconstruction(truth, exact, 8).scale, sim.scale);
  synth::ReconstructionSimOptions noisy;
  noisy.severity_sigma = 0;
  noisy.rotation_sigma_deg = 0.5;
  const FrameVsTruth g = frame_vs_truth(side, synth::simulate_reconstruction(truth, noisy, 7).model, truth, {0, 0});
  EXPECT_GT(g.rotation_error_deg, 0.2);
  EXPECT_LT(g.rotation_error_deg, 2.0);
}

TEST(ReconstructionFrame, DefaultSourceTurnsAndScalesThePromptsWhereTheTruthWouldNot) {
  test::TempDir dir;
  synth::write_world(frame_free_world(), dir.file("world"));
  const RenderDatasetSummary truth = render(dir.file("world"), dir.file("truth"), GeometrySource::Synthetic);
  const RenderDatasetSummary rec = render(dir.file("world"), dir.file("rec"), GeometrySource::Auto);
  const RenderDatasetSummary logged = render(dir.file("world"), dir.file("log"), GeometrySource::Reconstructed, true);
  ASSERT_EQ(truth.frames.size(), 9u);
  ASSERT_EQ(rec.frames.size(), 9u);
  ASSERT_EQ(logged.frames.size(), 9u);
  int turned = 0;
  for (size_t k = 0; k < 9; ++k) {
    EXPECT_LT(turn_of(truth.frames[k]), 1e-3) << "the world's own frame is north-up";
    EXPECT_NEAR(truth.frames[k]["frame"]["scale"].get<double>(), 1.0, 1e-6) << "and metric";
    turned += turn_of(rec.frames[k]) > 10;
    EXPECT_GT(std::abs(rec.frames[k]["frame"]["scale"].get<double>() - 1), 1e-4) << "the altitude guess is off";
    EXPECT_LT(turn_of(logged.frames[k]), 10.0) << "a 5 degree compass turns it north-up";
  }
  EXPECT_GE(turned, 7);
  // The sidecar says which frame the prompt is in, and that the truth is for the report only.
  std::ifstream in(dir.file("rec/" + rec.frames[0]["place"].get<std::string>() + ".json"));
  nlohmann::json side;
  in >> side;
  EXPECT_EQ(side["geometry"], "reconstruction+depth_fusion");
  EXPECT_TRUE(side["evaluation_only"].contains("note"));
}

// render.per_image writes one prompt per UAV image beside the place's, and data.prompts_per_image
// reads them: every drone image of the dataset finds its own.
TEST(ReconstructionFrame, PerImagePromptsAreWrittenForEveryImageAndReadBack) {
  test::TempDir dir;
  synth::write_world(frame_free_world(), dir.file("world"));
  const RenderDatasetSummary s =
      render(dir.file("world"), dir.file("p"), GeometrySource::Auto, false, "per_image: true\n");
  EXPECT_EQ(s.failed, 0);
  ComponentConfig spec("dataset", "university1652");
  Field<ComponentConfig>::read(parse_yaml("type: university1652\nroot: " + dir.file("world") +
                                              "\nprompts_root: " + dir.file("p") + "\nprompts_per_image: true\n",
                                          "t"),
                               spec, "data");
  BuildContext ctx;
  auto ds = build_component<DatasetFamily>(spec, ctx);
  std::set<std::string> prompts;
  for (const auto& d : ds->train_drone()) {
    EXPECT_TRUE(fs::exists(d.prompt)) << d.prompt;
    prompts.insert(d.prompt);
  }
  EXPECT_EQ(prompts.size(), ds->train_drone().size());  // one each, not the place's
}

}  // namespace
}  // namespace dul
