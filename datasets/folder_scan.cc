// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "datasets/folder_scan.h"

#include <algorithm>
#include <filesystem>

namespace fs = std::filesystem;

namespace dul {
namespace {

// What a non-regular entry is, followed through links as a reader would open it.
std::string entry_kind(const fs::path& p) {
  std::error_code ec;
  const fs::file_status st = fs::status(p, ec);
  if (ec || st.type() == fs::file_type::not_found)
    return fs::is_symlink(fs::symlink_status(p, ec)) ? "a dangling link" : "missing";
  switch (st.type()) {
    case fs::file_type::directory:
      return "a folder";
    case fs::file_type::fifo:
      return "a FIFO";
    case fs::file_type::character:
    case fs::file_type::block:
      return "a device";
    case fs::file_type::socket:
      return "a socket";
    default:
      return "not a regular file";
  }
}

}  // namespace

bool is_image_file(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".bmp" || ext == ".webp" || ext == ".tif" ||
         ext == ".tiff";
}

bool is_place_id(const std::string& name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](unsigned char c) { return std::isdigit(c); });
}

void require_dir(const std::string& dir, const std::string& what) {
  if (!fs::is_directory(dir)) throw FormatError(dir + ": missing folder (expected by the " + what + " layout)");
}

void require_split_dir(const std::string& dir, const std::string& what) {
  if (!fs::exists(dir)) throw SplitAbsent(dir + ": missing folder (expected by the " + what + " layout)");
  require_dir(dir, what);
}

std::vector<ScannedClass> scan_class_folders(const std::string& dir, ScanIssues& issues) {
  require_dir(dir, "dataset");
  std::vector<ScannedClass> classes;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    const bool digits = is_place_id(name);
    std::error_code ec;
    const bool is_dir = e.is_directory(ec);  // a link loop or an unreadable entry is no folder
    if (!is_dir || !digits) {
      issues.stray.push_back(e.path().string() + ": not a place folder (" +
                             (is_dir ? "its name is not an integer place id" : "not a folder") + "), skipped");
      continue;
    }
    // Up to 18 digits always fit in int64; University-1652 and SUES-200 use 4.
    if (name.size() > 18)
      throw FormatError(e.path().string() + ": place id of " + std::to_string(name.size()) +
                        " digits, more than the 18 a label holds");
    ScannedClass c;
    c.name = name;
    c.dir = e.path().string();
    c.label = std::stoll(name);
    for (const auto& f : fs::directory_iterator(e.path())) {
      if (!is_image_file(f.path().string())) continue;
      std::error_code fec;
      if (f.is_regular_file(fec))
        c.files.push_back(f.path().string());
      else
        issues.bad.push_back(f.path().string() + ": an image entry that is " + entry_kind(f.path()) +
                             ", not a regular file");
    }
    std::sort(c.files.begin(), c.files.end());
    classes.push_back(std::move(c));
  }
  std::sort(classes.begin(), classes.end(),
            [](const ScannedClass& a, const ScannedClass& b) { return a.name < b.name; });
  std::sort(issues.stray.begin(), issues.stray.end());
  std::sort(issues.bad.begin(), issues.bad.end());
  return classes;
}

}  // namespace dul
