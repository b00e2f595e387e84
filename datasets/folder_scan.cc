#include "datasets/folder_scan.h"

#include <algorithm>
#include <filesystem>

#include "core/error.h"

namespace fs = std::filesystem;

namespace dul {

bool is_image_file(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".bmp" || ext == ".webp" || ext == ".tif" ||
         ext == ".tiff";
}

void require_dir(const std::string& dir, const std::string& what) {
  if (!fs::is_directory(dir)) throw FormatError(dir + ": missing folder (expected by the " + what + " layout)");
}

std::vector<ScannedClass> scan_class_folders(const std::string& dir) {
  require_dir(dir, "dataset");
  std::vector<ScannedClass> classes;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_directory()) continue;
    ScannedClass c;
    c.name = e.path().filename().string();
    c.dir = e.path().string();
    if (c.name.empty() || !std::all_of(c.name.begin(), c.name.end(), [](unsigned char ch) { return std::isdigit(ch); }))
      throw FormatError(c.dir + ": class folder name is not an integer place id");
    c.label = std::stoll(c.name);
    for (const auto& f : fs::directory_iterator(e.path()))
      if (f.is_regular_file() && is_image_file(f.path().string())) c.files.push_back(f.path().string());
    std::sort(c.files.begin(), c.files.end());
    classes.push_back(std::move(c));
  }
  std::sort(classes.begin(), classes.end(), [](const ScannedClass& a, const ScannedClass& b) { return a.name < b.name; });
  return classes;
}

}  // namespace dul
