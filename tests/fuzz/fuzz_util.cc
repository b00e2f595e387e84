#include "fuzz_util.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace dul::fuzz {

const std::string& scratch_dir() {
  static const std::string dir = [] {
    const fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    const fs::path d = base / ("dul-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d.string();
  }();
  return dir;
}

std::string write_scratch(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = scratch_dir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

std::vector<std::string> split_parts(const uint8_t* data, size_t size, size_t parts) {
  const std::string text(reinterpret_cast<const char*>(data), size), sep = "\n===\n";
  std::vector<std::string> out;
  size_t from = 0;
  while (out.size() + 1 < parts) {
    const size_t at = text.find(sep, from);
    if (at == std::string::npos) break;
    out.push_back(text.substr(from, at - from));
    from = at + sep.size();
  }
  out.push_back(text.substr(from));
  return out;
}

std::string write_model_files(const uint8_t* data, size_t size, const std::string& folder,
                              const std::vector<std::string>& names) {
  const auto parts = split_parts(data, size, names.size());
  fs::create_directories(scratch_dir() + "/" + folder);
  for (size_t k = 0; k < names.size(); ++k) {
    const std::string p = k < parts.size() ? parts[k] : std::string();
    write_scratch(folder + "/" + names[k], reinterpret_cast<const uint8_t*>(p.data()), p.size());
  }
  return scratch_dir() + "/" + folder;
}

}  // namespace dul::fuzz
