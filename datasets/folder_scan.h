// Scanning a benchmark's class folders as the reference code does (torchvision's ImageFolder):
// class folders and files in sorted order, image files by extension, the label the integer value
// of the class folder's name. Empty class folders are legal (University-1652's train/google has
// them); a class folder whose name is not an integer is an error naming it.
#pragma once

#include <string>
#include <vector>

namespace dul {

struct ScannedClass {
  std::string name;  // folder name
  int64_t label = -1;
  std::string dir;                 // full path
  std::vector<std::string> files;  // full paths of its images, sorted
};

bool is_image_file(const std::string& path);

// Classes under `dir` (which must exist: a FormatError names it otherwise).
std::vector<ScannedClass> scan_class_folders(const std::string& dir);

// Throws FormatError "<dir>: missing folder (expected by the <what> layout)" if absent.
void require_dir(const std::string& dir, const std::string& what);

}  // namespace dul
