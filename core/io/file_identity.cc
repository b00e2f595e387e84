#include "core/io/file_identity.h"

#include <sys/stat.h>

#include <cstdint>
#include <fstream>
#include <iterator>

#include <fmt/format.h>

namespace dul {

std::string file_content_key(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return path;
  if (st.st_nlink > 1) return fmt::format("ino:{}:{}", st.st_dev, st.st_ino);
  std::ifstream in(path, std::ios::binary);
  if (!in) return path;
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  uint64_t h = 1469598103934665603ULL;  // FNV-1a
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ULL;
  return fmt::format("sum:{}:{:016x}", bytes.size(), h);
}

}  // namespace dul
