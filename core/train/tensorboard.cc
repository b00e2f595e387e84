#include "core/train/tensorboard.h"

#include <unistd.h>

#include <array>
#include <chrono>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"

namespace dul {

namespace {

std::array<uint32_t, 256> crc_table() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0x82F63B78u ^ (c >> 1) : c >> 1;  // Castagnoli, reflected
    t[i] = c;
  }
  return t;
}

// Protobuf wire encoding, just what Event and Summary need.
void varint(std::string& s, uint64_t v) {
  while (v >= 0x80) {
    s += static_cast<char>((v & 0x7f) | 0x80);
    v >>= 7;
  }
  s += static_cast<char>(v);
}
void key(std::string& s, int field, int wire) {
  varint(s, static_cast<uint64_t>(field) << 3 | static_cast<uint64_t>(wire));
}
void field_bytes(std::string& s, int field, const std::string& bytes) {
  key(s, field, 2);
  varint(s, bytes.size());
  s += bytes;
}
void field_varint(std::string& s, int field, uint64_t v) {
  key(s, field, 0);
  varint(s, v);
}
void field_double(std::string& s, int field, double v) {
  key(s, field, 1);
  char b[8];
  std::memcpy(b, &v, 8);
  s.append(b, 8);
}
void field_float(std::string& s, int field, float v) {
  key(s, field, 5);
  char b[4];
  std::memcpy(b, &v, 4);
  s.append(b, 4);
}

double now() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

// Event { wall_time = 1; step = 2; file_version = 3; summary = 5 }
std::string event(int64_t step, const std::string* file_version, const std::string* summary) {
  std::string e;
  field_double(e, 1, now());
  field_varint(e, 2, static_cast<uint64_t>(step));
  if (file_version) field_bytes(e, 3, *file_version);
  if (summary) field_bytes(e, 5, *summary);
  return e;
}

}  // namespace

uint32_t crc32c(const uint8_t* data, size_t n) {
  static const auto table = crc_table();
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) c = table[(c ^ data[i]) & 0xff] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

uint32_t masked_crc32c(const uint8_t* data, size_t n) {
  const uint32_t c = crc32c(data, n);
  return ((c >> 15) | (c << 17)) + 0xa282ead8u;
}

TensorBoardWriter::TensorBoardWriter(const std::string& dir) {
  std::filesystem::create_directories(dir);
  char host[256] = "localhost";
  ::gethostname(host, sizeof host - 1);
  path_ = fmt::format("{}/events.out.tfevents.{}.{}", dir, static_cast<int64_t>(now()), host);
  out_.open(path_, std::ios::binary | std::ios::trunc);
  if (!out_) throw Error(path_ + ": cannot create the TensorBoard event file");
  const std::string version = "brain.Event:2";
  write_event(event(0, &version, nullptr));
  flush();
}

void TensorBoardWriter::write_event(const std::string& e) {
  std::lock_guard<std::mutex> lock(mu_);
  uint8_t len[8];
  const uint64_t n = e.size();
  for (int i = 0; i < 8; ++i) len[i] = static_cast<uint8_t>(n >> (8 * i));
  const uint32_t lc = masked_crc32c(len, 8), dc = masked_crc32c(reinterpret_cast<const uint8_t*>(e.data()), e.size());
  out_.write(reinterpret_cast<const char*>(len), 8);
  out_.write(reinterpret_cast<const char*>(&lc), 4);
  out_.write(e.data(), static_cast<std::streamsize>(e.size()));
  out_.write(reinterpret_cast<const char*>(&dc), 4);
}

void TensorBoardWriter::scalar(const std::string& tag, double value, int64_t step) {
  // Summary { repeated Value value = 1 }; Value { tag = 1; simple_value = 2 }
  std::string v;
  field_bytes(v, 1, tag);
  field_float(v, 2, static_cast<float>(value));
  std::string summary;
  field_bytes(summary, 1, v);
  write_event(event(step, nullptr, &summary));
}

void TensorBoardWriter::image(const std::string& tag, const cv::Mat& img, int64_t step) {
  std::vector<uint8_t> png;
  cv::imencode(".png", img, png);
  // Image { height = 1; width = 2; colorspace = 3; encoded_image_string = 4 }
  std::string im;
  field_varint(im, 1, static_cast<uint64_t>(img.rows));
  field_varint(im, 2, static_cast<uint64_t>(img.cols));
  field_varint(im, 3, static_cast<uint64_t>(img.channels() == 1 ? 1 : 3));
  field_bytes(im, 4, std::string(png.begin(), png.end()));
  std::string v;
  field_bytes(v, 1, tag);
  field_bytes(v, 4, im);
  std::string summary;
  field_bytes(summary, 1, v);
  write_event(event(step, nullptr, &summary));
}

void TensorBoardWriter::flush() {
  std::lock_guard<std::mutex> lock(mu_);
  out_.flush();
}

std::vector<std::string> read_tfrecords(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(path + ": cannot open");
  std::vector<std::string> out;
  while (true) {
    uint8_t len[8];
    in.read(reinterpret_cast<char*>(len), 8);
    if (in.gcount() == 0) break;
    if (in.gcount() != 8) throw FormatError(path + ": truncated record length");
    uint32_t lc = 0, dc = 0;
    in.read(reinterpret_cast<char*>(&lc), 4);
    if (lc != masked_crc32c(len, 8))
      throw FormatError(path + ": bad length CRC in record " + std::to_string(out.size()));
    uint64_t n = 0;
    for (int i = 7; i >= 0; --i) n = (n << 8) | len[i];
    std::string data(n, '\0');
    in.read(data.data(), static_cast<std::streamsize>(n));
    in.read(reinterpret_cast<char*>(&dc), 4);
    if (!in || dc != masked_crc32c(reinterpret_cast<const uint8_t*>(data.data()), n))
      throw FormatError(path + ": bad data CRC in record " + std::to_string(out.size()));
    out.push_back(std::move(data));
  }
  return out;
}

}  // namespace dul
