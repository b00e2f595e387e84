// Set-level scoring (both directions from one set of descriptors), the paper-ordered tables and
// the descriptor readouts.
#include <gtest/gtest.h>

#include <filesystem>

#include <torch/torch.h>
#include <opencv2/core.hpp>

#include "core/config/loader.h"
#include "core/config/yaml_io.h"
#include "core/io/image_io.h"
#include "core/registry/build_context.h"
#include "datasets/cross_view_dataset.h"
#include "retrieval/dataset_eval.h"
#include "retrieval/descriptors.h"
#include "tests/test_util.h"

namespace dul {
namespace {

DescriptorSet one_hot(const std::vector<int64_t>& labels, int64_t dim) {
  DescriptorSet s;
  s.labels = labels;
  s.descriptors = torch::zeros({static_cast<int64_t>(labels.size()), dim});
  for (size_t i = 0; i < labels.size(); ++i) {
    s.descriptors[static_cast<int64_t>(i)][labels[i] % dim] = 1;
    s.paths.push_back("img" + std::to_string(i));
  }
  return s;
}

TEST(DatasetEval, BothDirectionsFromOneSetAndThePapersColumnOrder) {
  SetDescriptors s;
  s.drone = one_hot({0, 0, 1, 1, 2}, 4);  // the last drone image, place 2, only in the gallery
  s.satellite = one_hot({0, 1, 2}, 4);
  s.query_drone = {0, 1, 2, 3};
  s.gallery_drone = {0, 1, 2, 3, 4};
  s.query_satellite = {0, 1};
  s.gallery_satellite = {0, 1, 2};
  s.drone.descriptors[3] = s.satellite.descriptors[2];  // one query of place 1 looks like place 2
  DatasetEvalOptions o;
  const DatasetEvalResult r = score_sets({s}, o);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].direction, "drone->satellite");
  EXPECT_DOUBLE_EQ(r.rows[0].report.metrics.r1, 75.0);
  EXPECT_EQ(r.rows[0].report.metrics.queries, 4);
  EXPECT_EQ(r.rows[1].direction, "satellite->drone");
  EXPECT_EQ(r.rows[1].report.metrics.gallery, 5);
  EXPECT_DOUBLE_EQ(r.rows[1].report.metrics.r1, 100.0);

  const auto flat = r.flat("val/");
  EXPECT_DOUBLE_EQ(flat.at("val/drone->satellite/R@1"), 75.0);
  const auto j = r.json();
  EXPECT_DOUBLE_EQ(j["drone_to_satellite"]["R@1"].get<double>(), 75.0);

  const std::string md = markdown_table({{"ours", &r}, {"baseline", &r}});
  EXPECT_NE(md.find("| Method | D->S R@1 | D->S AP | S->D R@1 | S->D AP |"), std::string::npos) << md;
  EXPECT_NE(md.find("| ours | 75.00 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| baseline | 75.00 |"), std::string::npos) << md;
}

TEST(DatasetEval, AltitudeSetsGetTheirOwnColumn) {
  SetDescriptors a;
  a.name = "150";
  a.drone = one_hot({0, 1}, 2);
  a.satellite = one_hot({0, 1}, 2);
  a.query_drone = a.gallery_drone = a.query_satellite = a.gallery_satellite = {0, 1};
  SetDescriptors b = a;
  b.name = "300";
  const DatasetEvalResult r = score_sets({a, b}, DatasetEvalOptions{});
  const std::string md = r.markdown("dul");
  EXPECT_NE(md.find("| Method | Set |"), std::string::npos) << md;
  EXPECT_NE(md.find("| dul | 150 m | 100.00 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| dul | 300 m |"), std::string::npos) << md;
  EXPECT_DOUBLE_EQ(r.flat().at("300/satellite->drone/AP"), 100.0);
}

// Counts what it describes; each image's descriptor is its mean colour.
class CountingDescriber : public Describer {
 public:
  int64_t drones = 0, satellites = 0;
  torch::Tensor drone(const DroneBatch& b) override {
    drones += b.image.size(0);
    return b.image.mean({2, 3});
  }
  torch::Tensor satellite(const SatelliteBatch& b) override {
    satellites += b.image.size(0);
    return b.image.mean({2, 3});
  }
};

// A query_drone image that is a gallery_drone image again (a copy or a link): each content is described
// once and every path keeps its row, its label and its own path. The same bytes under another
// place stay apart (the label is part of what a descriptor may depend on).
TEST(DatasetEval, CopiesOfOneImageAreDescribedOnce) {
  namespace fs = std::filesystem;
  test::TempDir d;
  const fs::path r(d.path());
  auto img = [&](const std::string& rel, int shade) {
    fs::create_directories((r / rel).parent_path());
    write_image((r / rel).string(), cv::Mat(16, 16, CV_8UC3, cv::Scalar(shade, 40, 200 - shade)));
  };
  img("test/gallery_drone/0001/image-01.jpeg", 10);
  img("test/gallery_drone/0001/image-02.jpeg", 60);
  img("test/gallery_drone/0002/image-01.jpeg", 10);  // the bytes of 0001's first image, another place
  img("test/gallery_drone/0003/image-01.jpeg", 120);
  fs::create_directories(r / "test/query_drone/0001");
  fs::copy_file(r / "test/gallery_drone/0001/image-01.jpeg", r / "test/query_drone/0001/image-01.jpeg");  // a copy
  fs::create_hard_link(r / "test/gallery_drone/0001/image-02.jpeg",
                       r / "test/query_drone/0001/image-02.jpeg");  // a link
  for (const char* p : {"0001", "0002", "0003"})
    img(std::string("test/gallery_satellite/") + p + "/" + p + ".jpg", 30 * std::stoi(p));
  fs::create_directories(r / "test/query_satellite/0001");
  fs::copy_file(r / "test/gallery_satellite/0001/0001.jpg", r / "test/query_satellite/0001/0001.jpg");

  ComponentConfig spec("dataset", "university1652");
  Field<ComponentConfig>::read(parse_yaml("type: university1652\nroot: " + r.string() + "\n", "test.yaml"), spec,
                               "data");
  BuildContext ctx;
  auto data = build_component<DatasetFamily>(spec, ctx);
  CountingDescriber c;
  const std::vector<SetDescriptors> sets = extract_sets(c, *data, data->eval_sets(), DatasetEvalOptions{});
  ASSERT_EQ(sets.size(), 1U);
  const SetDescriptors& s = sets[0];
  EXPECT_EQ(c.drones, 4);      // 6 paths: two of the query's are the gallery's again
  EXPECT_EQ(c.satellites, 3);  // 4 paths
  ASSERT_EQ(s.drone.paths.size(), 6U);
  ASSERT_EQ(s.drone.descriptors.size(0), 6);
  ASSERT_EQ(s.query_drone.size(), 2U);
  for (size_t k = 0; k < 2; ++k) {
    const size_t q = s.query_drone[k], g = s.gallery_drone[k];  // both lists in sorted order: 0001's images first
    EXPECT_NE(s.drone.paths[q], s.drone.paths[g]);
    EXPECT_NE(s.drone.paths[q].find("query_drone"), std::string::npos) << s.drone.paths[q];
    EXPECT_EQ(s.drone.labels[q], s.drone.labels[g]);
    EXPECT_TRUE(
        torch::equal(s.drone.descriptors[static_cast<int64_t>(q)], s.drone.descriptors[static_cast<int64_t>(g)]));
  }
  const DatasetEvalResult res = score_sets(sets, DatasetEvalOptions{});
  EXPECT_EQ(res.rows[0].report.metrics.queries, 2);
  EXPECT_EQ(res.rows[1].report.metrics.gallery, 4);
}

TEST(Descriptors, Readouts) {
  const torch::Tensor z = torch::randn({2, 4, 8, 8});
  DescriptorOptions o;
  EXPECT_TRUE(torch::equal(apply_readout(z, o), z.flatten(1)));
  o.readout = Readout::AvgPool;
  o.pool_size = 2;
  const torch::Tensor a = apply_readout(z, o);
  EXPECT_EQ(a.sizes(), (std::vector<int64_t>{2, 16}));
  EXPECT_NEAR(a[0][0].item<double>(), z[0][0].slice(0, 0, 4).slice(1, 0, 4).mean().item<double>(), 1e-6);
  o.readout = Readout::Gem;
  o.gem_p = 1.0;  // GeM with p = 1 is the mean of |z|, signed by the mean
  const torch::Tensor g = apply_readout(z.abs(), o);
  EXPECT_TRUE(torch::allclose(g, apply_readout(z.abs(), DescriptorOptions{Readout::AvgPool, 2}), 1e-5, 1e-6));
  o.gem_p = 50.0;  // large p approaches the max
  const torch::Tensor m = apply_readout(z.abs(), o);
  const double cell_max = z[1][0].slice(0, 4, 8).slice(1, 4, 8).abs().max().item<double>();
  EXPECT_LE(m[1][3].item<double>(), cell_max + 1e-5);
  EXPECT_GE(m[1][3].item<double>(), 0.9 * cell_max);
}

}  // namespace
}  // namespace dul
