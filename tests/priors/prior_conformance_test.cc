// Every prior source the sources register, for every prior kind: it builds from its defaults for
// the kinds it makes, or refuses naming what it lacks (a key of its schema, or the kinds it
// makes); what it builds turns a UAV image of the synthetic world into nothing (an image it
// cannot serve) or a map of the image's size in its kind's format: edges 8-bit 0/255, semantic
// ids 8- or 16-bit, depth 16-bit.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/config/loader.h"
#include "core/error.h"
#include "core/io/image_io.h"
#include "core/prior_kinds.h"
#include "core/registry/build_context.h"
#include "core/registry/plugin_catalog.h"
#include "datasets/synthetic/world.h"
#include "priors/prior_source.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

bool names_a_key_or_the_kinds(const std::string& what, const std::string& plugin) {
  if (what.find("cannot produce") != std::string::npos) return true;
  for (const KeyDoc& k : find_family("prior")->find(plugin)->schema())
    if (what.find(k.path) != std::string::npos) return true;
  return false;
}

TEST(PriorConformance, EveryRegisteredSourceBuildsOrSaysWhyAndMakesMapsInItsKindsFormat) {
  const std::set<std::string> names = test::registrations_in_sources().at("prior");
  ASSERT_GE(names.size(), 5u);
  test::TempDir d;
  auto o = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
  synth::write_world(o, d.file("world"));
  const std::string place = synth::world_ids(o).train[0];
  PriorInput in;
  in.root = d.file("world");
  in.place = place;
  in.rel = "train/drone/" + place + "/image-01.jpeg";
  in.image = in.root + "/" + in.rel;
  in.bgr = read_image(in.image, cv::IMREAD_COLOR);
  ASSERT_FALSE(in.bgr.empty());

  int served = 0;
  for (const std::string& name : names) {
    for (int kind : {kPriorEdge, kPriorSemantic, kPriorDepth}) {
      SCOPED_TRACE(name + " for " + kPriorNames[static_cast<size_t>(kind)]);
      BuildContext ctx;
      ctx.provide(PriorKindWanted{kind});
      std::shared_ptr<PriorSource> src;
      try {
        src = build_component<PriorFamily>(ComponentConfig("prior", name), ctx);
      } catch (const Error& e) {
        EXPECT_TRUE(names_a_key_or_the_kinds(e.what(), name)) << e.what();
        continue;
      }
      std::optional<PriorMap> m;
      try {
        m = src->compute(in);
      } catch (const Error& e) {
        // A source that needs files beside the dataset (stage 1's geometry) names them.
        EXPECT_NE(std::string(e.what()).find('/'), std::string::npos) << e.what();
        continue;
      }
      if (!m) continue;
      ++served;
      EXPECT_EQ(m->map.rows, in.bgr.rows);
      EXPECT_EQ(m->map.cols, in.bgr.cols);
      EXPECT_EQ(m->map.channels(), 1);
      if (kind == kPriorEdge) {
        EXPECT_EQ(m->map.depth(), CV_8U);
        EXPECT_EQ(cv::countNonZero(m->map != 0 & m->map != 255), 0) << "edges other than 0 and 255";
      } else if (kind == kPriorSemantic) {
        EXPECT_TRUE(m->map.depth() == CV_8U || m->map.depth() == CV_16U);
      } else {
        EXPECT_EQ(m->map.depth(), CV_16U);
      }
    }
  }
  EXPECT_GE(served, 4);  // canny, segment_classical, ground_plane, ground_truth (2 kinds) at least
}

}  // namespace
}  // namespace dul
