// COLMAP's sparse model files (cameras, images, points3D), in the text (.txt) and binary (.bin)
// formats COLMAP writes. Poses follow COLMAP: world-to-camera, x_cam = R(q) * x_world + t, with
// q = (w, x, y, z); camera axes x right, y down, z forward.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace dul::colmap {

struct Camera {
  uint32_t id = 0;
  std::string model = "PINHOLE";  // SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, ...
  uint64_t width = 0, height = 0;
  std::vector<double> params;  // in COLMAP's order for the model

  // Focal lengths and principal point, whatever the model (distortion ignored).
  double fx() const;
  double fy() const;
  double cx() const;
  double cy() const;
};

struct Point2D {
  double x = 0, y = 0;
  int64_t point3d_id = -1;
};

struct Image {
  uint32_t id = 0;
  std::array<double, 4> q{1, 0, 0, 0};  // w, x, y, z
  std::array<double, 3> t{0, 0, 0};
  uint32_t camera_id = 0;
  std::string name;
  std::vector<Point2D> points2d;

  // Row-major 3x3 rotation (world to camera) and the camera centre in world coordinates.
  std::array<double, 9> rotation() const;
  std::array<double, 3> center() const;
};

struct Point3D {
  uint64_t id = 0;
  std::array<double, 3> xyz{0, 0, 0};
  std::array<uint8_t, 3> rgb{0, 0, 0};
  double error = 0;
  std::vector<std::pair<uint32_t, uint32_t>> track;  // (image id, point2D index)
};

struct Model {
  std::map<uint32_t, Camera> cameras;
  std::map<uint32_t, Image> images;
  std::map<uint64_t, Point3D> points;
};

// Number of parameters of a camera model; 0 for an unknown model name.
int model_num_params(const std::string& model);

// Reads <dir>/{cameras,images,points3D}.bin, or the .txt files when no .bin exist.
// points3D may be absent. Throws FormatError naming the file (and the line for text).
Model read_model(const std::string& dir);
Model read_text_model(const std::string& dir);
Model read_binary_model(const std::string& dir);

// Writes the three text files (atomically).
void write_text_model(const std::string& dir, const Model& model);

// Quaternion (w, x, y, z) of a row-major rotation matrix, w >= 0.
std::array<double, 4> quaternion_from_rotation(const std::array<double, 9>& r);

}  // namespace dul::colmap
