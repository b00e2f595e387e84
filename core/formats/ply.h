// Coloured point clouds as PLY files (binary little-endian written; ASCII and binary
// little-endian read, with float or double coordinates and uchar colours, which covers COLMAP's
// fused.ply and most tools' output).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace dul {

struct PointCloud {
  std::vector<std::array<float, 3>> xyz;
  std::vector<std::array<uint8_t, 3>> rgb;  // empty or one per point
  size_t size() const { return xyz.size(); }
  void reserve(size_t n) {
    xyz.reserve(n);
    rgb.reserve(n);
  }
  void add(float x, float y, float z, uint8_t r, uint8_t g, uint8_t b) {
    xyz.push_back({x, y, z});
    rgb.push_back({r, g, b});
  }
};

// Atomic write.
void write_ply(const std::string& path, const PointCloud& cloud);
// Throws FormatError naming the file and the defect.
PointCloud read_ply(const std::string& path);

}  // namespace dul
