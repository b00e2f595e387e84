#include <gtest/gtest.h>

#include "core/error.h"
#include "core/formats/colmap_model.h"
#include "core/formats/ply.h"
#include "tests/test_util.h"

namespace dul {
namespace {

TEST(Ply, BinaryRoundTripAndAsciiRead) {
  test::TempDir d;
  PointCloud c;
  c.add(1.5f, -2.0f, 3.25f, 10, 20, 30);
  c.add(0.0f, 0.0f, -1.0f, 255, 0, 128);
  write_ply(d.file("a.ply"), c);
  PointCloud back = read_ply(d.file("a.ply"));
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back.xyz[0][2], 3.25f);
  EXPECT_EQ(back.rgb[1][2], 128);
  test::write_text(d.file("b.ply"),
                   "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\n"
                   "property float nx\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
                   "1 2 3 0.5 4 5 6\n7 8 9 0.5 10 11 12\n");
  PointCloud a = read_ply(d.file("b.ply"));
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a.xyz[1][0], 7.0f);
  EXPECT_EQ(a.rgb[1][0], 10);
  std::string bytes = test::read_text(d.file("a.ply"));
  test::write_bytes(d.file("cut.ply"), bytes.substr(0, bytes.size() - 5));
  EXPECT_THROW(read_ply(d.file("cut.ply")), FormatError);
}

TEST(Colmap, TextModelRoundTripAndPoseMath) {
  test::TempDir d;
  colmap::Model m;
  m.cameras[1] = colmap::Camera{1, "PINHOLE", 640, 480, {500, 510, 320, 240}};
  m.cameras[2] = colmap::Camera{2, "SIMPLE_RADIAL", 640, 480, {450, 320, 240, 0.01}};
  // A rotation of 90 degrees about z, camera centre at (1, 2, 3).
  std::array<double, 9> R = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  colmap::Image im;
  im.id = 7;
  im.camera_id = 1;
  im.name = "image-01.jpeg";
  im.q = colmap::quaternion_from_rotation(R);
  im.t = {-(R[0] * 1 + R[1] * 2 + R[2] * 3), -(R[3] * 1 + R[4] * 2 + R[5] * 3), -(R[6] * 1 + R[7] * 2 + R[8] * 3)};
  im.points2d = {{10.5, 20.5, 3}, {1, 2, -1}};
  m.images[7] = im;
  colmap::Image bare = im;
  bare.id = 8;
  bare.name = "with space.jpg";
  bare.points2d.clear();
  m.images[8] = bare;
  m.points[3] = colmap::Point3D{3, {0.5, 1.5, 2.5}, {1, 2, 3}, 0.7, {{7, 0}}};
  colmap::write_text_model(d.path(), m);
  colmap::Model back = colmap::read_text_model(d.path());
  ASSERT_EQ(back.images.size(), 2u);
  EXPECT_EQ(back.images.at(8).name, "with space.jpg");
  EXPECT_TRUE(back.images.at(8).points2d.empty());
  EXPECT_EQ(back.images.at(7).points2d.size(), 2u);
  EXPECT_EQ(back.images.at(7).points2d[1].point3d_id, -1);
  const auto c = back.images.at(7).center();
  EXPECT_NEAR(c[0], 1, 1e-9);
  EXPECT_NEAR(c[1], 2, 1e-9);
  EXPECT_NEAR(c[2], 3, 1e-9);
  const auto R2 = back.images.at(7).rotation();
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(R2[k], R[k], 1e-12);
  EXPECT_EQ(back.cameras.at(2).fy(), 450);
  EXPECT_EQ(back.cameras.at(2).cx(), 320);
  EXPECT_EQ(back.points.at(3).track.size(), 1u);
  test::write_text(d.file("cameras.txt"), "1 PINHOLE 640 480 500 510\n");
  try {
    colmap::read_text_model(d.path());
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("cameras.txt:1: PINHOLE needs 4 parameters, found 2"), std::string::npos)
        << e.what();
  }
}

// Binary models: every count is checked against the bytes left before anything is allocated,
// and images must name a camera of cameras.bin (as the text reader requires).
std::string u32(uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); }
std::string u64(uint64_t v) { return std::string(reinterpret_cast<const char*>(&v), 8); }
std::string f64(double v) { return std::string(reinterpret_cast<const char*>(&v), 8); }

std::string one_pinhole_camera() {
  std::string b = u64(1) + u32(1) + u32(1) /* PINHOLE */ + u64(640) + u64(480);
  for (double p : {500.0, 500.0, 320.0, 240.0}) b += f64(p);
  return b;
}

std::string image_record(uint32_t camera_id, uint64_t points) {
  std::string b = u32(1);
  for (double q : {1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0}) b += f64(q);
  return b + u32(camera_id) + std::string("a.jpg") + '\0' + u64(points);
}

TEST(Colmap, BinaryModelCountsAreBoundedByTheFile) {
  test::TempDir d;
  test::write_bytes(d.file("cameras.bin"), one_pinhole_camera());
  // 160 bytes that claim 2^40 2-D points: an error naming the file, not 24 TB of vector.
  std::string images = u64(1) + image_record(1, uint64_t{1} << 40);
  images.resize(160, '\0');
  test::write_bytes(d.file("images.bin"), images);
  try {
    colmap::read_binary_model(d.path());
    FAIL() << "expected FormatError";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("images.bin"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("do not fit"), std::string::npos) << e.what();
  }
  test::write_bytes(d.file("images.bin"), u64(uint64_t{1} << 50));
  EXPECT_THROW(colmap::read_binary_model(d.path()), FormatError);
}

TEST(Colmap, BinaryImageOfAnUnknownCameraIsRejected) {
  test::TempDir d;
  test::write_bytes(d.file("cameras.bin"), one_pinhole_camera());
  test::write_bytes(d.file("images.bin"), u64(1) + image_record(9, 0));
  try {
    colmap::read_binary_model(d.path());
    FAIL() << "expected FormatError";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown camera 9"), std::string::npos) << e.what();
  }
  test::write_bytes(d.file("images.bin"), u64(1) + image_record(1, 0));
  EXPECT_EQ(colmap::read_binary_model(d.path()).images.size(), 1u);
}

}  // namespace
}  // namespace dul
