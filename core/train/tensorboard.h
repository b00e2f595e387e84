// TensorBoard event files written natively: TFRecord framing (uint64 length, masked CRC32C of
// the length, the serialized Event, masked CRC32C of the data) around hand-encoded protobuf
// Events (wall_time, step, file_version, and Summary values: simple_value scalars, PNG images).
#pragma once

#include <cstdint>
#include <fstream>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace dul {

uint32_t crc32c(const uint8_t* data, size_t n);
uint32_t masked_crc32c(const uint8_t* data, size_t n);

class TensorBoardWriter {
 public:
  // Creates <dir>/events.out.tfevents.<seconds>.<host> and writes the file_version event.
  explicit TensorBoardWriter(const std::string& dir);
  void scalar(const std::string& tag, double value, int64_t step);
  void image(const std::string& tag, const cv::Mat& bgr, int64_t step);  // 8-bit BGR or grey
  void flush();
  const std::string& path() const { return path_; }

 private:
  void write_event(const std::string& event);
  std::string path_;
  std::ofstream out_;
  std::mutex mu_;
};

// For tests and tools: the records of an event file (CRCs verified; throws FormatError otherwise).
std::vector<std::string> read_tfrecords(const std::string& path);

}  // namespace dul
