// The ground fill (geometry/ground_fill.h): a nadir view over a plane gives each hole pixel the
// colour of the ground point under it; a view too low fills nothing; the steepest view wins.
#include <gtest/gtest.h>

#include <array>

#include <opencv2/imgcodecs.hpp>

#include "core/formats/colmap_model.h"
#include "datasets/synthetic/render.h"
#include "geometry/ground_fill.h"
#include "tests/test_util.h"

namespace dul {
namespace {

// A 100 x 100 pinhole camera (f = 50 px) at `centre`, its rotation (world to camera) `R`.
void add_view(colmap::Model& m, uint32_t id, const std::string& name, const std::array<double, 9>& R,
              const std::array<double, 3>& centre) {
  synth::PinholeCamera cam;
  cam.width = cam.height = 100;
  cam.fx = cam.fy = cam.cx = cam.cy = 50;
  cam.R = R;
  cam.C = centre;
  m.cameras[id] = cam.colmap_camera(id);
  m.images[id] = cam.colmap_image(id, id, name);
}

// Looking straight down: camera x = world x, camera y = world -y (image rows go south).
constexpr std::array<double, 9> kNadir = {1, 0, 0, 0, -1, 0, 0, 0, -1};

struct Scene {
  test::TempDir d;
  GroundPlane plane;                                 // z = 0, up: +z; u east, v north
  OrthoGrid grid = make_grid(0, 0, 30, 30, 1.0, 1);  // 30 x 30 px of 1 m around the origin
  cv::Mat image = cv::Mat(30, 30, CV_8UC3, cv::Scalar(7, 7, 7));
  cv::Mat holes = cv::Mat(30, 30, CV_8U, cv::Scalar(255));
  colmap::Model poses;
  std::vector<std::string> files;

  // A view image: the west half red, the east half blue (BGR).
  std::string write_view(const std::string& name, const cv::Scalar& west, const cv::Scalar& east) {
    cv::Mat img(100, 100, CV_8UC3, east);
    img(cv::Rect(0, 0, 50, 100)).setTo(west);
    const std::string path = d.file(name);
    cv::imwrite(path, img);
    files.push_back(path);
    return path;
  }
};

TEST(GroundFill, ANadirViewPaintsTheGroundUnderItAndLeavesTheRestToInpainting) {
  Scene s;
  s.write_view("down.png", {0, 0, 255}, {255, 0, 0});
  add_view(s.poses, 1, "down.png", kNadir, {0, 0, 10});  // from 10 m up it sees 20 x 20 m
  const GroundFillReport r =
      fill_holes_from_ground_plane(s.image, s.holes, s.grid, s.plane, 1, 1, s.poses, s.files, 20);
  EXPECT_EQ(r.views, 1);
  EXPECT_EQ(r.filled, 20 * 20);
  EXPECT_EQ(r.holes_left, 30 * 30 - 20 * 20);
  EXPECT_EQ(cv::countNonZero(s.holes), 30 * 30 - 20 * 20);
  // u = -5 m (column 10) lies west: red; u = +5 m (column 20) east: blue; outside: untouched.
  EXPECT_EQ(s.image.at<cv::Vec3b>(15, 10), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(s.image.at<cv::Vec3b>(15, 20), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(s.image.at<cv::Vec3b>(15, 2), cv::Vec3b(7, 7, 7));
  EXPECT_EQ(s.holes.at<uint8_t>(15, 2), 255);
}

TEST(GroundFill, PixelsThatAreNoHolesKeepTheirColour) {
  Scene s;
  s.write_view("down.png", {0, 0, 255}, {255, 0, 0});
  add_view(s.poses, 1, "down.png", kNadir, {0, 0, 10});
  s.holes(cv::Rect(0, 0, 30, 15)).setTo(0);  // the north half was reconstructed
  fill_holes_from_ground_plane(s.image, s.holes, s.grid, s.plane, 1, 1, s.poses, s.files, 20);
  EXPECT_EQ(s.image.at<cv::Vec3b>(10, 10), cv::Vec3b(7, 7, 7));
  EXPECT_EQ(s.image.at<cv::Vec3b>(20, 10), cv::Vec3b(0, 0, 255));
}

TEST(GroundFill, TheSteepestViewWinsAndALowOneFillsNothing) {
  Scene s;
  s.write_view("steep.png", {0, 255, 0}, {0, 255, 0});
  s.write_view("high.png", {0, 0, 255}, {0, 0, 255});
  add_view(s.poses, 1, "steep.png", kNadir, {1, 0, 20});  // a touch off the vertical
  add_view(s.poses, 2, "high.png", kNadir, {0, 0, 10});   // right above the centre, nearer
  fill_holes_from_ground_plane(s.image, s.holes, s.grid, s.plane, 1, 1, s.poses, s.files, 20);
  EXPECT_EQ(s.image.at<cv::Vec3b>(15, 14), cv::Vec3b(0, 0, 255));  // u = -0.5: the view at u = 0 is steeper
  EXPECT_EQ(s.image.at<cv::Vec3b>(15, 16), cv::Vec3b(0, 255, 0));  // u = +1.5: nearer the steep view's foot

  Scene low;
  low.write_view("low.png", {0, 0, 255}, {255, 0, 0});
  add_view(low.poses, 1, "low.png", kNadir, {0, 0, 10});
  const GroundFillReport r = fill_holes_from_ground_plane(low.image, low.holes, low.grid, low.plane, 1, 1, low.poses,
                                                          low.files, 89);  // nothing is seen at 89 degrees but the foot
  EXPECT_LE(r.filled, 4);
}

TEST(GroundFill, AModelInOtherUnitsIsScaledBackToIt) {
  Scene s;
  s.write_view("down.png", {0, 0, 255}, {255, 0, 0});
  add_view(s.poses, 1, "down.png", kNadir, {0, 0, 1});  // the model in tenths: 1 unit = 10 m
  const GroundFillReport r =
      fill_holes_from_ground_plane(s.image, s.holes, s.grid, s.plane, 10, 1, s.poses, s.files, 20);
  EXPECT_EQ(r.filled, 20 * 20);
  EXPECT_EQ(s.image.at<cv::Vec3b>(15, 10), cv::Vec3b(0, 0, 255));
}

}  // namespace
}  // namespace dul
