#include "core/formats/ply.h"

#include <cstring>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/io/atomic_file.h"

namespace dul {

void write_ply(const std::string& path, const PointCloud& cloud) {
  const bool color = cloud.rgb.size() == cloud.xyz.size() && !cloud.xyz.empty();
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\ncomment written by dul\nelement vertex " << cloud.size()
    << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (color) h << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  h << "end_header\n";
  std::string bytes = h.str();
  const size_t stride = 12 + (color ? 3 : 0);
  const size_t head = bytes.size();
  bytes.resize(head + stride * cloud.size());
  char* p = bytes.data() + head;
  for (size_t i = 0; i < cloud.size(); ++i, p += stride) {
    std::memcpy(p, cloud.xyz[i].data(), 12);
    if (color) std::memcpy(p + 12, cloud.rgb[i].data(), 3);
  }
  write_file_atomic(path, bytes);
}

namespace {

struct Property {
  std::string name, type;
  size_t offset = 0, size = 0;
};

size_t type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

double read_value(const char* p, const std::string& t) {
  if (t == "float" || t == "float32") {
    float v;
    std::memcpy(&v, p, 4);
    return v;
  }
  if (t == "double" || t == "float64") {
    double v;
    std::memcpy(&v, p, 8);
    return v;
  }
  if (t == "uchar" || t == "uint8") return static_cast<uint8_t>(*p);
  if (t == "char" || t == "int8") return static_cast<int8_t>(*p);
  if (t == "ushort" || t == "uint16") {
    uint16_t v;
    std::memcpy(&v, p, 2);
    return v;
  }
  if (t == "short" || t == "int16") {
    int16_t v;
    std::memcpy(&v, p, 2);
    return v;
  }
  if (t == "int" || t == "int32") {
    int32_t v;
    std::memcpy(&v, p, 4);
    return v;
  }
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

}  // namespace

PointCloud read_ply(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(path + ": cannot open PLY file");
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0)
    throw FormatError(path + ": not a PLY file (no 'ply' magic)");
  std::string format;
  size_t vertices = 0;
  bool in_vertex = false, vertex_seen = false;
  std::vector<Property> props;
  size_t stride = 0;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      ls >> format;
    } else if (word == "element") {
      std::string name;
      size_t count = 0;
      ls >> name >> count;
      if (vertex_seen && name != "vertex") in_vertex = false;  // later elements are ignored
      if (name == "vertex") {
        if (vertex_seen) throw FormatError(path + ": two vertex elements");
        vertices = count;
        in_vertex = vertex_seen = true;
      } else if (!vertex_seen) {
        throw FormatError(path + ": element '" + name + "' before the vertex element is not supported");
      }
    } else if (word == "property" && in_vertex) {
      std::string type, name;
      ls >> type;
      if (type == "list") throw FormatError(path + ": list properties on vertices are not supported");
      ls >> name;
      size_t s = type_size(type);
      if (!s) throw FormatError(path + ": unknown property type '" + type + "'");
      props.push_back({name, type, stride, s});
      stride += s;
    } else if (word == "end_header") {
      break;
    }
  }
  if (line.rfind("end_header", 0) != 0) throw FormatError(path + ": header has no end_header");
  if (format != "binary_little_endian" && format != "ascii")
    throw FormatError(path + ": unsupported PLY format '" + format + "' (ascii or binary_little_endian)");
  auto find = [&](std::initializer_list<const char*> names) -> const Property* {
    for (const char* n : names)
      for (const auto& p : props)
        if (p.name == n) return &p;
    return nullptr;
  };
  const Property* px = find({"x"});
  const Property* py = find({"y"});
  const Property* pz = find({"z"});
  if (!px || !py || !pz) throw FormatError(path + ": vertices lack x, y or z");
  const Property* pr = find({"red", "diffuse_red", "r"});
  const Property* pg = find({"green", "diffuse_green", "g"});
  const Property* pb = find({"blue", "diffuse_blue", "b"});
  const bool color = pr && pg && pb;

  PointCloud cloud;
  cloud.reserve(vertices);
  if (format == "ascii") {
    std::vector<double> vals(props.size());
    for (size_t i = 0; i < vertices; ++i) {
      for (auto& v : vals)
        if (!(in >> v))
          throw FormatError(path + ": truncated at vertex " + std::to_string(i) + " of " + std::to_string(vertices));
      auto idx = [&](const Property* p) { return vals[static_cast<size_t>(p - props.data())]; };
      cloud.xyz.push_back({static_cast<float>(idx(px)), static_cast<float>(idx(py)), static_cast<float>(idx(pz))});
      if (color)
        cloud.rgb.push_back(
            {static_cast<uint8_t>(idx(pr)), static_cast<uint8_t>(idx(pg)), static_cast<uint8_t>(idx(pb))});
    }
    return cloud;
  }
  std::vector<char> buf(stride * vertices);
  in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
  if (static_cast<size_t>(in.gcount()) != buf.size())
    throw FormatError(path + ": truncated: " + std::to_string(vertices) + " vertices of " + std::to_string(stride) +
                      " bytes declared, " + std::to_string(in.gcount()) + " bytes present");
  for (size_t i = 0; i < vertices; ++i) {
    const char* row = buf.data() + i * stride;
    cloud.xyz.push_back({static_cast<float>(read_value(row + px->offset, px->type)),
                         static_cast<float>(read_value(row + py->offset, py->type)),
                         static_cast<float>(read_value(row + pz->offset, pz->type))});
    if (color)
      cloud.rgb.push_back({static_cast<uint8_t>(read_value(row + pr->offset, pr->type)),
                           static_cast<uint8_t>(read_value(row + pg->offset, pg->type)),
                           static_cast<uint8_t>(read_value(row + pb->offset, pb->type))});
  }
  return cloud;
}

}  // namespace dul
