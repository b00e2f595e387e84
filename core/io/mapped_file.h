// A whole file mapped into memory, read-only as far as the file is concerned: MAP_PRIVATE with
// write access, so a tensor that views the mapping may be modified in place (copy on write) and
// the file never changes. Mapped lazily: a read fault maps the page cache's pages (the kernel
// maps 16 pages around each fault). MAP_POPULATE is not used: on a writable private mapping it
// breaks copy-on-write for every page at open, i.e. copies the file into fresh memory, whose
// first touch is the slow kind here (both ways timed: docs/performance.md, "Memory").
//
// Files dul writes are replaced by rename (core/io/atomic_file.h), which leaves a live mapping of
// the old file intact; a file truncated in place by another program while mapped would not be.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace dul {

class MappedFile {
 public:
  // Throws FormatError naming the file when it cannot be opened, is not a regular file, or the
  // mapping fails. An empty file maps to size() == 0 and data() == nullptr.
  static std::shared_ptr<const MappedFile> open(const std::string& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  const uint8_t* data() const { return static_cast<const uint8_t*>(map_); }
  uint8_t* mutable_data() const { return static_cast<uint8_t*>(map_); }  // private pages: the file stays as it is
  size_t size() const { return size_; }
  const std::string& path() const { return path_; }

 private:
  MappedFile() = default;
  std::string path_;
  void* map_ = nullptr;
  size_t size_ = 0;
};

}  // namespace dul
