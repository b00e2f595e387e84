#include "core/formats/colmap_model.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/atomic_file.h"

namespace fs = std::filesystem;

namespace dul::colmap {
namespace {

struct ModelRow {
  int id;
  const char* name;
  int params;
};
// COLMAP's camera model table (src/colmap/sensor/models.h).
constexpr ModelRow kModels[] = {
    {0, "SIMPLE_PINHOLE", 3},
    {1, "PINHOLE", 4},
    {2, "SIMPLE_RADIAL", 4},
    {3, "RADIAL", 5},
    {4, "OPENCV", 8},
    {5, "OPENCV_FISHEYE", 8},
    {6, "FULL_OPENCV", 12},
    {7, "FOV", 5},
    {8, "SIMPLE_RADIAL_FISHEYE", 4},
    {9, "RADIAL_FISHEYE", 5},
    {10, "THIN_PRISM_FISHEYE", 12},
};

const ModelRow* model_by_name(const std::string& n) {
  for (const auto& r : kModels)
    if (n == r.name) return &r;
  return nullptr;
}
const ModelRow* model_by_id(int id) {
  for (const auto& r : kModels)
    if (id == r.id) return &r;
  return nullptr;
}

bool single_focal(const std::string& model) {
  return model == "SIMPLE_PINHOLE" || model == "SIMPLE_RADIAL" || model == "RADIAL" || model == "FOV" ||
         model == "SIMPLE_RADIAL_FISHEYE" || model == "RADIAL_FISHEYE";
}

// Data lines of a COLMAP text file (comments and blank lines skipped, line numbers kept).
std::vector<std::pair<int, std::string>> data_lines(const std::string& path, bool keep_blank) {
  std::ifstream in(path);
  if (!in) throw FormatError(path + ": cannot open");
  std::vector<std::pair<int, std::string>> out;
  std::string line;
  int no = 0;
  while (std::getline(in, line)) {
    ++no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') continue;
    if (line.empty() && !keep_blank) continue;
    out.emplace_back(no, line);
  }
  return out;
}

[[noreturn]] void bad_line(const std::string& path, int line, const std::string& what) {
  throw FormatError(path + ":" + std::to_string(line) + ": " + what);
}

// A binary model file read front to back; every count is checked against the bytes left in the
// file before anything is allocated for it (a 160-byte file cannot ask for 1.8 GB).
class BinReader {
 public:
  explicit BinReader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw FormatError(path + ": cannot open");
    std::error_code ec;
    left_ = fs::file_size(path, ec);
    if (ec) throw FormatError(path + ": cannot read the file size (" + ec.message() + ")");
  }
  template <class T>
  T get() {
    T v;
    if (left_ < sizeof(T)) throw FormatError(path_ + ": truncated binary model file");
    in_.read(reinterpret_cast<char*>(&v), sizeof(T));
    if (!in_) throw FormatError(path_ + ": truncated binary model file");
    left_ -= sizeof(T);
    return v;
  }
  // A count of `what` entries of at least `min_bytes` each.
  uint64_t count(const char* what, uint64_t min_bytes) {
    const auto n = get<uint64_t>();
    if (n > left_ / min_bytes)
      throw FormatError(fmt::format("{}: {} {} do not fit in the {} bytes left in the file", path_, n, what, left_));
    return n;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ifstream in_;
  uint64_t left_ = 0;
};

}  // namespace

int model_num_params(const std::string& model) {
  const ModelRow* r = model_by_name(model);
  return r ? r->params : 0;
}

double Camera::fx() const { return params.empty() ? 0 : params[0]; }
double Camera::fy() const { return single_focal(model) ? fx() : (params.size() > 1 ? params[1] : 0); }
double Camera::cx() const {
  size_t i = single_focal(model) ? 1 : 2;
  return params.size() > i ? params[i] : 0;
}
double Camera::cy() const {
  size_t i = single_focal(model) ? 2 : 3;
  return params.size() > i ? params[i] : 0;
}

std::array<double, 9> Image::rotation() const {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  const double a = w / n, b = x / n, c = y / n, d = z / n;
  return {1 - 2 * (c * c + d * d), 2 * (b * c - a * d),     2 * (b * d + a * c),
          2 * (b * c + a * d),     1 - 2 * (b * b + d * d), 2 * (c * d - a * b),
          2 * (b * d - a * c),     2 * (c * d + a * b),     1 - 2 * (b * b + c * c)};
}

std::array<double, 3> Image::center() const {
  auto r = rotation();  // C = -R^T t
  return {-(r[0] * t[0] + r[3] * t[1] + r[6] * t[2]), -(r[1] * t[0] + r[4] * t[1] + r[7] * t[2]),
          -(r[2] * t[0] + r[5] * t[1] + r[8] * t[2])};
}

std::array<double, 4> quaternion_from_rotation(const std::array<double, 9>& m) {
  const double tr = m[0] + m[4] + m[8];
  double w, x, y, z;
  if (tr > 0) {
    double s = std::sqrt(tr + 1.0) * 2;
    w = 0.25 * s;
    x = (m[7] - m[5]) / s;
    y = (m[2] - m[6]) / s;
    z = (m[3] - m[1]) / s;
  } else if (m[0] > m[4] && m[0] > m[8]) {
    double s = std::sqrt(1.0 + m[0] - m[4] - m[8]) * 2;
    w = (m[7] - m[5]) / s;
    x = 0.25 * s;
    y = (m[1] + m[3]) / s;
    z = (m[2] + m[6]) / s;
  } else if (m[4] > m[8]) {
    double s = std::sqrt(1.0 + m[4] - m[0] - m[8]) * 2;
    w = (m[2] - m[6]) / s;
    x = (m[1] + m[3]) / s;
    y = 0.25 * s;
    z = (m[5] + m[7]) / s;
  } else {
    double s = std::sqrt(1.0 + m[8] - m[0] - m[4]) * 2;
    w = (m[3] - m[1]) / s;
    x = (m[2] + m[6]) / s;
    y = (m[5] + m[7]) / s;
    z = 0.25 * s;
  }
  if (w < 0) w = -w, x = -x, y = -y, z = -z;
  return {w, x, y, z};
}

Model read_text_model(const std::string& dir) {
  Model m;
  const std::string cam_path = dir + "/cameras.txt";
  for (const auto& [no, line] : data_lines(cam_path, false)) {
    std::istringstream ls(line);
    Camera c;
    if (!(ls >> c.id >> c.model >> c.width >> c.height))
      bad_line(cam_path, no, "expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS");
    const ModelRow* r = model_by_name(c.model);
    if (!r) bad_line(cam_path, no, "unknown camera model '" + c.model + "'");
    double p;
    while (ls >> p) c.params.push_back(p);
    if (static_cast<int>(c.params.size()) != r->params)
      bad_line(
          cam_path, no,
          c.model + " needs " + std::to_string(r->params) + " parameters, found " + std::to_string(c.params.size()));
    m.cameras[c.id] = c;
  }
  const std::string img_path = dir + "/images.txt";
  auto lines = data_lines(img_path, true);
  // Blank lines are kept because an image's POINTS2D line may be empty; drop leading ones.
  size_t i = 0;
  while (i < lines.size()) {
    if (lines[i].second.empty()) {
      ++i;
      continue;
    }
    const auto& [no, line] = lines[i];
    std::istringstream ls(line);
    Image im;
    if (!(ls >> im.id >> im.q[0] >> im.q[1] >> im.q[2] >> im.q[3] >> im.t[0] >> im.t[1] >> im.t[2] >> im.camera_id))
      bad_line(img_path, no, "expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
    std::getline(ls >> std::ws, im.name);
    if (im.name.empty()) bad_line(img_path, no, "image without a NAME");
    if (!m.cameras.count(im.camera_id)) bad_line(img_path, no, "unknown CAMERA_ID " + std::to_string(im.camera_id));
    ++i;
    if (i < lines.size()) {
      std::istringstream ps(lines[i].second);
      Point2D p;
      while (ps >> p.x >> p.y >> p.point3d_id) im.points2d.push_back(p);
      ++i;
    }
    m.images[im.id] = std::move(im);
  }
  const std::string pts_path = dir + "/points3D.txt";
  if (fs::exists(pts_path)) {
    for (const auto& [no, line] : data_lines(pts_path, false)) {
      std::istringstream ls(line);
      Point3D p;
      int r, g, b;
      if (!(ls >> p.id >> p.xyz[0] >> p.xyz[1] >> p.xyz[2] >> r >> g >> b >> p.error))
        bad_line(pts_path, no, "expected POINT3D_ID X Y Z R G B ERROR TRACK[]");
      p.rgb = {static_cast<uint8_t>(r), static_cast<uint8_t>(g), static_cast<uint8_t>(b)};
      uint32_t img, idx;
      while (ls >> img >> idx) p.track.emplace_back(img, idx);
      m.points[p.id] = std::move(p);
    }
  }
  return m;
}

Model read_binary_model(const std::string& dir) {
  Model m;
  {
    BinReader in(dir + "/cameras.bin");
    const uint64_t n = in.count("cameras", 4 + 4 + 8 + 8);
    for (uint64_t k = 0; k < n; ++k) {
      Camera c;
      c.id = in.get<uint32_t>();
      const int model_id = in.get<int32_t>();
      const ModelRow* r = model_by_id(model_id);
      if (!r) throw FormatError(in.path() + ": unknown camera model id " + std::to_string(model_id));
      c.model = r->name;
      c.width = in.get<uint64_t>();
      c.height = in.get<uint64_t>();
      for (int j = 0; j < r->params; ++j) c.params.push_back(in.get<double>());
      m.cameras[c.id] = c;
    }
  }
  {
    BinReader in(dir + "/images.bin");
    const uint64_t n = in.count("images", 4 + 7 * 8 + 4 + 1 + 8);
    for (uint64_t k = 0; k < n; ++k) {
      Image im;
      im.id = in.get<uint32_t>();
      for (auto& v : im.q) v = in.get<double>();
      for (auto& v : im.t) v = in.get<double>();
      im.camera_id = in.get<uint32_t>();
      if (!m.cameras.count(im.camera_id))
        throw FormatError(fmt::format("{}: image {} names unknown camera {}", in.path(), im.id, im.camera_id));
      char ch;
      while ((ch = in.get<char>()) != '\0') im.name += ch;
      const uint64_t np = in.count("2-D points", 8 + 8 + 8);
      im.points2d.resize(np);
      for (auto& p : im.points2d) {
        p.x = in.get<double>();
        p.y = in.get<double>();
        p.point3d_id = static_cast<int64_t>(in.get<uint64_t>());  // 2^64-1 reads as -1
      }
      m.images[im.id] = std::move(im);
    }
  }
  const std::string path = dir + "/points3D.bin";
  if (fs::exists(path)) {
    BinReader in(path);
    const uint64_t n = in.count("points", 8 + 3 * 8 + 3 + 8 + 8);
    for (uint64_t k = 0; k < n; ++k) {
      Point3D p;
      p.id = in.get<uint64_t>();
      for (auto& v : p.xyz) v = in.get<double>();
      for (auto& v : p.rgb) v = in.get<uint8_t>();
      p.error = in.get<double>();
      const uint64_t len = in.count("track entries", 4 + 4);
      for (uint64_t j = 0; j < len; ++j) {
        const auto img = in.get<uint32_t>();
        const auto idx = in.get<uint32_t>();
        p.track.emplace_back(img, idx);
      }
      m.points[p.id] = std::move(p);
    }
  }
  return m;
}

Model read_model(const std::string& dir) {
  if (fs::exists(dir + "/cameras.bin") && fs::exists(dir + "/images.bin")) return read_binary_model(dir);
  if (fs::exists(dir + "/cameras.txt") && fs::exists(dir + "/images.txt")) return read_text_model(dir);
  throw FormatError(dir + ": no COLMAP model (cameras/images .bin or .txt) in this folder");
}

void write_text_model(const std::string& dir, const Model& m) {
  fs::create_directories(dir);
  std::ostringstream c;
  c << std::setprecision(17);
  c << "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
    << "# Number of cameras: " << m.cameras.size() << "\n";
  for (const auto& [id, cam] : m.cameras) {
    c << id << " " << cam.model << " " << cam.width << " " << cam.height;
    for (double p : cam.params) c << " " << p;
    c << "\n";
  }
  write_file_atomic(dir + "/cameras.txt", c.str());

  std::ostringstream im;
  im << std::setprecision(17);
  im << "# Image list with two lines of data per image:\n"
     << "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
     << "# Number of images: " << m.images.size() << "\n";
  for (const auto& [id, img] : m.images) {
    im << id << " " << img.q[0] << " " << img.q[1] << " " << img.q[2] << " " << img.q[3] << " " << img.t[0] << " "
       << img.t[1] << " " << img.t[2] << " " << img.camera_id << " " << img.name << "\n";
    for (size_t k = 0; k < img.points2d.size(); ++k)
      im << (k ? " " : "") << img.points2d[k].x << " " << img.points2d[k].y << " " << img.points2d[k].point3d_id;
    im << "\n";
  }
  write_file_atomic(dir + "/images.txt", im.str());

  std::ostringstream p;
  p << std::setprecision(17);
  p << "# 3D point list with one line of data per point:\n"
    << "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
    << "# Number of points: " << m.points.size() << "\n";
  for (const auto& [id, pt] : m.points) {
    p << id << " " << pt.xyz[0] << " " << pt.xyz[1] << " " << pt.xyz[2] << " " << int(pt.rgb[0]) << " "
      << int(pt.rgb[1]) << " " << int(pt.rgb[2]) << " " << pt.error;
    for (const auto& [img, idx] : pt.track) p << " " << img << " " << idx;
    p << "\n";
  }
  write_file_atomic(dir + "/points3D.txt", p.str());
}

}  // namespace dul::colmap
