// Seed corpora of the fuzz targets (tests/fuzz/), written by the project's own writers when
// DUL_FUZZ_CORPUS names a folder (scripts/fuzz.sh sets it); skipped otherwise.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/core.hpp>

#include "core/formats/colmap_model.h"
#include "core/formats/npy.h"
#include "core/io/image_io.h"
#include "core/io/safetensors.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

template <class T>
std::string raw(T v) {
  return std::string(reinterpret_cast<const char*>(&v), sizeof v);
}

TEST(FuzzCorpus, WritesTheSeeds) {
  const char* env = std::getenv("DUL_FUZZ_CORPUS");
  if (!env || !*env) GTEST_SKIP() << "DUL_FUZZ_CORPUS not set";
  const fs::path root(env);
  auto dir = [&](const std::string& target) {
    fs::create_directories(root / target);
    return root / target;
  };

  const std::vector<float> w(12, 0.25f);
  const std::vector<int64_t> ids{0, 1, -1};
  write_safetensors((dir("safetensors") / "two.safetensors").string(),
                    {{"a.weight", DType::F32, {3, 4}, w.data()}, {"ids", DType::I64, {3}, ids.data()}},
                    {{"producer", "dul"}});
  write_npy_f32((dir("npy") / "f32.npy").string(), w.data(), {3, 4});
  write_npy_i64((dir("npy") / "i64.npy").string(), ids.data(), {3});

  test::write_text((dir("yaml_config") / "base.yaml").string(),
                   test::read_text(test::source_path("configs/base.yaml")));
  test::write_text((dir("yaml_config") / "anchors.yaml").string(),
                   "a: &x {k: [1, 2.5, .inf, 'q']}\nb: *x\nc: {<<: *x, k: 3}\nd:\n  _delete_: true\n  e: null\n");

  colmap::Model m;
  m.cameras[1] = colmap::Camera{1, "PINHOLE", 64, 48, {50, 50, 32, 24}};
  colmap::Image im;
  im.id = 1;
  im.camera_id = 1;
  im.name = "a.jpg";
  im.q = {1, 0, 0, 0};
  im.t = {0, 0, 1};
  im.points2d = {{1.5, 2.5, 1}, {3, 4, -1}};
  m.images[1] = im;
  m.points[1] = colmap::Point3D{1, {0.5, 1.5, 2.5}, {1, 2, 3}, 0.7, {{1, 0}}};
  test::TempDir t;
  colmap::write_text_model(t.path(), m);
  test::write_text((dir("colmap_text") / "model.txt").string(),
                   slurp(fs::path(t.path()) / "cameras.txt") + "\n===\n" + slurp(fs::path(t.path()) / "images.txt") +
                       "\n===\n" + slurp(fs::path(t.path()) / "points3D.txt"));
  std::string cams = raw<uint64_t>(1) + raw<uint32_t>(1) + raw<int32_t>(1) + raw<uint64_t>(64) + raw<uint64_t>(48);
  for (double p : {50.0, 50.0, 32.0, 24.0}) cams += raw(p);
  std::string imgs = raw<uint64_t>(1) + raw<uint32_t>(1);
  for (double q : {1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0}) imgs += raw(q);
  imgs += raw<uint32_t>(1) + std::string("a.jpg") + '\0' + raw<uint64_t>(1) + raw(1.5) + raw(2.5) + raw<uint64_t>(1);
  std::string pts = raw<uint64_t>(1) + raw<uint64_t>(1) + raw(0.5) + raw(1.5) + raw(2.5) +
                    std::string("\x01\x02\x03", 3) + raw(0.7) + raw<uint64_t>(1) + raw<uint32_t>(1) + raw<uint32_t>(0);
  test::write_bytes((dir("colmap_binary") / "model.bin").string(), cams + "\n===\n" + imgs + "\n===\n" + pts);

  cv::Mat img(12, 16, CV_8UC3, cv::Scalar(10, 120, 240));
  write_image((dir("image") / "a.png").string(), img);
  write_image((dir("image") / "a.jpg").string(), img, 90);
  cv::Mat grey16(8, 8, CV_16U, cv::Scalar(1234));
  write_image((dir("image") / "depth16.png").string(), grey16);
  // The header reader's seeds: the same images, and a BMP, WebP and TIFF header of its own.
  for (const char* name : {"a.png", "a.jpg", "depth16.png"})
    fs::copy_file(dir("image") / name, dir("image_header") / name, fs::copy_options::overwrite_existing);
  const unsigned char bmp[26] = {'B', 'M', 0, 0, 0, 0, 0, 0, 0, 0, 54, 0, 0, 0, 40, 0, 0, 0, 16, 0, 0, 0, 12, 0, 0, 0};
  test::write_bytes((dir("image_header") / "a.bmp").string(),
                    std::string(reinterpret_cast<const char*>(bmp), sizeof bmp));
  const unsigned char webp[30] = {'R', 'I', 'F', 'F', 22, 0, 0, 0, 'W', 'E', 'B', 'P', 'V', 'P', '8',
                                  'X', 10,  0,   0,   0,  0, 0, 0, 0,   15,  0,   0,   11,  0,   0};
  test::write_bytes((dir("image_header") / "a.webp").string(),
                    std::string(reinterpret_cast<const char*>(webp), sizeof webp));
  const unsigned char tif[] = {'I', 'I', 42, 0, 8, 0, 0, 0, 2, 0, 0, 1,  3, 0, 1, 0, 0, 0, 16,
                               0,   0,   0,  1, 1, 3, 0, 1, 0, 0, 0, 12, 0, 0, 0, 0, 0, 0, 0};
  test::write_bytes((dir("image_header") / "a.tif").string(),
                    std::string(reinterpret_cast<const char*>(tif), sizeof tif));
  test::write_text(
      (dir("bundle_manifest") / "bundle.json").string(),
      "{\"format\": \"dul-bundle-1\", \"lora\": \"separate\", \"t_star\": 200, \"readout\": \"latent\", "
      "\"checksums\": {\"model.safetensors\": {\"w\": \"0123456789abcdef\"}, \"lora.safetensors\": {}}}\n");
  for (const char* target : {"safetensors", "npy", "yaml_config", "colmap_text", "colmap_binary", "image",
                             "image_header", "bundle_manifest"})
    EXPECT_FALSE(fs::is_empty(root / target)) << target;
}

}  // namespace
}  // namespace dul
