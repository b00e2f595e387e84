// Crash-safe file writes: data goes to a temporary file in the destination's folder, is
// fsync'd, then renamed over the destination (and the folder fsync'd). A reader, or a run
// killed at any moment, sees the old file or the new one, never a half-written one.
#pragma once

#include <cstddef>
#include <string>

namespace dul {

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);  // creates missing folders and the temporary file; throws Error on failure
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();  // removes the temporary file unless commit() succeeded

  void write(const void* data, size_t size);
  void commit();  // fsync, rename, fsync the folder
  const std::string& temp_path() const { return temp_; }

 private:
  std::string path_;
  std::string temp_;
  int fd_ = -1;
  bool committed_ = false;
};

void write_file_atomic(const std::string& path, const void* data, size_t size);
inline void write_file_atomic(const std::string& path, const std::string& bytes) {
  write_file_atomic(path, bytes.data(), bytes.size());
}

}  // namespace dul
