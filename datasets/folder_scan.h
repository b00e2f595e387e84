// Scanning a benchmark's class folders as the reference code does (torchvision's ImageFolder):
// class folders and files in sorted order, image files by extension, the label the integer value
// of the class folder's name. Empty class folders are legal (University-1652's train/google has
// them). What ImageFolder would trip over is named, never dropped in silence: a folder or file
// whose name is not a place id (`.ipynb_checkpoints`, `notes.txt`) is skipped and listed as
// stray; an image entry that is not a regular file (a folder named x.jpg, a FIFO, a dangling
// link, a link to a device) is listed as bad; a place id too long for 64 bits is an error.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/error.h"

namespace dul {

struct ScannedClass {
  std::string name;  // folder name
  int64_t label = -1;
  std::string dir;                 // full path
  std::vector<std::string> files;  // full paths of its images, sorted
};

// What a scan skipped, each entry a full sentence naming the path.
struct ScanIssues {
  std::vector<std::string> stray;  // not a place folder: skipped
  std::vector<std::string> bad;    // image entries that cannot be read as files
};

// A split whose top folder is absent: datasets may ship only some splits. Any other problem of
// the layout is a plain FormatError.
struct SplitAbsent : FormatError {
  using FormatError::FormatError;
};

bool is_image_file(const std::string& path);
// A folder name that is a place id: digits only (the benchmarks use 4), not empty.
bool is_place_id(const std::string& name);

// Classes under `dir` (which must exist: a FormatError names it otherwise); what it skipped is
// appended to `issues`.
std::vector<ScannedClass> scan_class_folders(const std::string& dir, ScanIssues& issues);

// Throws FormatError "<dir>: missing folder (expected by the <what> layout)" if absent.
void require_dir(const std::string& dir, const std::string& what);
// The same for a split's top folder, as SplitAbsent.
void require_split_dir(const std::string& dir, const std::string& what);

}  // namespace dul
