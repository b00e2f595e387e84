#include "core/formats/npy.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/atomic_file.h"

namespace dul {

int64_t NpyArray::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

namespace {

std::string header_for(const std::string& descr, const std::vector<int64_t>& shape) {
  std::string s = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (";
  for (size_t i = 0; i < shape.size(); ++i)
    s += std::to_string(shape[i]) + (shape.size() == 1 || i + 1 < shape.size() ? "," : "");
  s += "), }";
  // Pad with spaces so that the data starts on a 64-byte boundary, newline-terminated.
  const size_t total = 10 + s.size() + 1;
  s.append((64 - total % 64) % 64, ' ');
  s += '\n';
  return s;
}

void write_npy(const std::string& path, const std::string& descr, const void* data, size_t bytes,
               const std::vector<int64_t>& shape) {
  const std::string h = header_for(descr, shape);
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  const uint16_t len = static_cast<uint16_t>(h.size());
  out += static_cast<char>(len & 0xff);
  out += static_cast<char>(len >> 8);
  out += h;
  AtomicFile f(path);
  f.write(out.data(), out.size());
  f.write(data, bytes);
  f.commit();
}

}  // namespace

void write_npy_f32(const std::string& path, const float* data, const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  write_npy(path, "<f4", data, static_cast<size_t>(n) * 4, shape);
}

void write_npy_i64(const std::string& path, const int64_t* data, const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  write_npy(path, "<i8", data, static_cast<size_t>(n) * 8, shape);
}

namespace {

// A non-negative decimal integer below 2^63, spaces around; "" when it is one, else what is wrong.
std::string parse_dim(const std::string& tok, int64_t& out) {
  const size_t b = tok.find_first_not_of(' '), e = tok.find_last_not_of(' ');
  const std::string t = b == std::string::npos ? "" : tok.substr(b, e - b + 1);
  if (t.empty() || t.find_first_not_of("0123456789") != std::string::npos) return "a non-negative integer expected";
  uint64_t v = 0;
  for (char c : t) {
    if (v > (static_cast<uint64_t>(INT64_MAX) - static_cast<uint64_t>(c - '0')) / 10) return "out of range";
    v = v * 10 + static_cast<uint64_t>(c - '0');
  }
  out = static_cast<int64_t>(v);
  return "";
}

}  // namespace

NpyHeader read_npy_header(std::istream& in, const std::string& path) {
  std::error_code ec;
  const uint64_t file_size = std::filesystem::file_size(path, ec);
  if (ec) throw FormatError(path + ": cannot read the file size (" + ec.message() + ")");
  char magic[8];
  in.read(magic, 8);
  if (!in || std::memcmp(magic, "\x93NUMPY", 6) != 0) throw FormatError(path + ": not a .npy file (bad magic)");
  const int major = static_cast<uint8_t>(magic[6]);
  uint32_t hlen = 0;
  uint8_t b[4] = {};
  uint64_t prefix = 10;
  if (major == 1) {
    in.read(reinterpret_cast<char*>(b), 2);
    hlen = b[0] | (b[1] << 8);
  } else if (major == 2 || major == 3) {
    in.read(reinterpret_cast<char*>(b), 4);
    hlen = b[0] | (b[1] << 8) | (b[2] << 16) | (static_cast<uint32_t>(b[3]) << 24);
    prefix = 12;
  } else {
    throw FormatError(path + ": unsupported .npy version " + std::to_string(major));
  }
  if (!in) throw FormatError(path + ": truncated .npy header");
  if (hlen > (1u << 20) || prefix + hlen > file_size)
    throw FormatError(fmt::format("{}: bad .npy header length {} (file of {} bytes)", path, hlen, file_size));
  std::string header(hlen, '\0');
  in.read(header.data(), hlen);
  if (!in) throw FormatError(path + ": truncated .npy header");
  NpyHeader h;
  h.data_offset = prefix + hlen;
  std::smatch m;
  if (!std::regex_search(header, m, std::regex("'descr':\\s*'([^']*)'")))
    throw FormatError(path + ": .npy header has no descr");
  h.descr = m[1];
  // [<|=] kind size: little-endian (or byte-sized) numbers only.
  const std::string& d = h.descr;
  if (d.size() != 3 || (d[0] != '<' && d[0] != '|' && d[0] != '=') ||
      std::string("fiub").find(d[1]) == std::string::npos || std::string("1248").find(d[2]) == std::string::npos)
    throw FormatError(path + ": unsupported .npy dtype '" + d + "' (little-endian f4, f8, i1-i8, u1-u4 or b1)");
  h.kind = d[1];
  h.item_size = d[2] - '0';
  if (std::regex_search(header, m, std::regex("'fortran_order':\\s*True")))
    throw FormatError(path + ": Fortran-ordered .npy arrays are not supported (save a C-ordered array)");
  if (!std::regex_search(header, m, std::regex("'shape':\\s*\\(([^)]*)\\)")))
    throw FormatError(path + ": .npy header has no shape");
  std::stringstream ss(m[1].str());
  std::string tok;
  uint64_t numel = 1;
  bool overflow = false;
  while (std::getline(ss, tok, ',')) {
    if (tok.find_first_not_of(' ') == std::string::npos) continue;  // the trailing comma of (n,)
    int64_t dim = 0;
    const std::string bad = parse_dim(tok, dim);
    if (!bad.empty()) throw FormatError(path + ": bad .npy shape entry '" + tok + "' (" + bad + ")");
    h.shape.push_back(dim);
    if (dim != 0 && numel > std::numeric_limits<uint64_t>::max() / static_cast<uint64_t>(dim)) overflow = true;
    numel *= static_cast<uint64_t>(dim);
  }
  if (overflow || numel > std::numeric_limits<uint64_t>::max() / 8)
    throw FormatError(fmt::format("{}: .npy shape {} overflows", path, m[1].str()));
  h.data_bytes = numel * static_cast<uint64_t>(h.item_size);
  // Checked before any buffer is made: a 128-byte file cannot ask for 800 MB.
  if (h.data_bytes > file_size - h.data_offset)
    throw FormatError(fmt::format("{}: truncated .npy data (the header asks for {} bytes, the file holds {})", path,
                                  h.data_bytes, file_size - h.data_offset));
  return h;
}

NpyArray read_npy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(path + ": cannot open .npy file");
  const NpyHeader h = read_npy_header(in, path);
  NpyArray a;
  a.dtype = h.descr;
  a.shape = h.shape;
  const char kind = h.kind;
  const int size = h.item_size;
  const std::string& d = h.descr;
  const int64_t n = a.numel();
  std::vector<char> raw(static_cast<size_t>(h.data_bytes));
  in.read(raw.data(), static_cast<std::streamsize>(raw.size()));
  if (static_cast<size_t>(in.gcount()) != raw.size())
    throw FormatError(path + ": truncated .npy data (" + std::to_string(in.gcount()) + " of " +
                      std::to_string(raw.size()) + " bytes)");
  a.f32.resize(static_cast<size_t>(n));
  a.is_integer = kind == 'i' || kind == 'u' || kind == 'b';
  if (a.is_integer) a.i64.resize(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    const char* p = raw.data() + i * size;
    double v = 0;
    int64_t iv = 0;
    if (kind == 'f' && size == 4) {
      float x;
      std::memcpy(&x, p, 4);
      v = x;
    } else if (kind == 'f' && size == 8) {
      double x;
      std::memcpy(&x, p, 8);
      v = x;
    } else if (kind == 'i' && size == 8) {
      std::memcpy(&iv, p, 8);
      v = static_cast<double>(iv);
    } else if (kind == 'i' && size == 4) {
      int32_t x;
      std::memcpy(&x, p, 4);
      iv = x;
      v = x;
    } else if (kind == 'i' && size == 2) {
      int16_t x;
      std::memcpy(&x, p, 2);
      iv = x;
      v = x;
    } else if (kind == 'i' && size == 1) {
      iv = static_cast<int8_t>(*p);
      v = static_cast<double>(iv);
    } else if (kind == 'u' && size == 1) {
      iv = static_cast<uint8_t>(*p);
      v = static_cast<double>(iv);
    } else if (kind == 'u' && size == 2) {
      uint16_t x;
      std::memcpy(&x, p, 2);
      iv = x;
      v = x;
    } else if (kind == 'u' && size == 4) {
      uint32_t x;
      std::memcpy(&x, p, 4);
      iv = x;
      v = x;
    } else if (kind == 'b' && size == 1) {
      iv = *p != 0;
      v = static_cast<double>(iv);
    } else
      throw FormatError(path + ": unsupported dtype '" + d + "'");
    a.f32[static_cast<size_t>(i)] = static_cast<float>(v);
    if (a.is_integer) a.i64[static_cast<size_t>(i)] = iv;
  }
  return a;
}

}  // namespace dul
