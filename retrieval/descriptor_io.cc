#include "retrieval/descriptor_io.h"

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <torch/torch.h>

#include "core/error.h"
#include "core/formats/npy.h"
#include "core/io/bounded_read.h"
#include "core/io/mapped_file.h"
#include "retrieval/scoring.h"

namespace dul {
namespace {

bool is_npy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(path + ": cannot open");
  char magic[6] = {};
  in.read(magic, 6);
  return in.gcount() == 6 && std::memcmp(magic, "\x93NUMPY", 6) == 0;
}

std::string shape_str(const std::vector<int64_t>& s) {
  std::string out = "(";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + ")";
}

}  // namespace

torch::Tensor load_descriptors(const std::string& path) {
  // Any size (the header's shape must match it), but a regular file: a FIFO or device is refused.
  check_regular_file(path, UINT64_MAX, "descriptor file");
  if (std::filesystem::exists(std::filesystem::path(path).parent_path() / kDescriptorSwapMarker))
    throw FormatError(path + ": its set was being replaced when `dul descriptors` stopped (" + kDescriptorSwapMarker +
                      " is beside it); run dul descriptors again");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(path + ": cannot open descriptor file");
  const NpyHeader h = read_npy_header(in, path);
  if (h.shape.size() != 2)
    throw FormatError(
        fmt::format("{}: descriptors must be a 2-D array [N, D], got shape {}", path, shape_str(h.shape)));
  if (h.shape[0] < 1 || h.shape[1] < 1)
    throw FormatError(fmt::format("{}: empty descriptor array of shape {}", path, shape_str(h.shape)));
  torch::ScalarType type;
  if (h.descr == "<f4" || h.descr == "=f4")
    type = torch::kFloat;
  else if (h.descr == "<f8" || h.descr == "=f8")
    type = torch::kDouble;
  else
    throw FormatError(path + ": descriptors must be float32 or float64 (little-endian), got dtype '" + h.descr + "'");
  in.close();
  // Mapped (core/io/mapped_file.h) and viewed without a copy: a fresh tensor would cost a page
  // fault per 4 KiB on its first touch. The finiteness check below is the first pass over the
  // data. The header's size check above guarantees that the file holds the data.
  const auto map = MappedFile::open(path);
  if (map->size() < h.data_offset + h.data_bytes) throw FormatError(path + ": the file changed while it was read");
  uint8_t* data = map->mutable_data() + h.data_offset;
  torch::Tensor t;
  if (reinterpret_cast<uintptr_t>(data) % static_cast<uintptr_t>(h.item_size) == 0) {
    t = torch::from_blob(
        data, {h.shape[0], h.shape[1]}, [keep = map](void*) mutable { keep.reset(); },
        torch::TensorOptions().dtype(type));
  } else {
    t = torch::empty({h.shape[0], h.shape[1]}, torch::TensorOptions().dtype(type));
    std::memcpy(t.data_ptr(), data, static_cast<size_t>(h.data_bytes));
  }
  if (type != torch::kFloat) t = t.to(torch::kFloat);
  const int64_t row = first_non_finite_row(t);
  if (row >= 0) throw FormatError(fmt::format("{}: descriptor row {} holds a NaN or infinite value", path, row));
  return t;
}

std::vector<int64_t> load_labels(const std::string& path) {
  check_regular_file(path, kMaxLabelFileBytes, "label file");
  if (is_npy(path)) {
    NpyArray a = read_npy(path);
    const bool column = a.shape.size() == 2 && a.shape[1] == 1;
    if (a.shape.size() != 1 && !column)
      throw FormatError(
          fmt::format("{}: labels must be a 1-D array [N] (or [N, 1]), got shape {}", path, shape_str(a.shape)));
    if (!a.is_integer)
      throw FormatError(path + ": labels must have an integer dtype (int64 preferred), got '" + a.dtype + "'");
    return a.i64;
  }
  std::istringstream in(read_bounded_text(path, kMaxLabelFileBytes, "label file"));
  std::vector<int64_t> out;
  std::string line;
  for (int lineno = 1; std::getline(in, line); ++lineno) {
    const size_t b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    const size_t e = line.find_last_not_of(" \t\r");
    const std::string tok = line.substr(b, e - b + 1);
    size_t used = 0;
    int64_t v = 0;
    try {
      v = std::stoll(tok, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != tok.size())
      throw FormatError(fmt::format("{}:{}: expected one integer label per line, found '{}'", path, lineno, tok));
    out.push_back(v);
  }
  if (out.empty()) throw FormatError(path + ": no labels");
  return out;
}

}  // namespace dul
