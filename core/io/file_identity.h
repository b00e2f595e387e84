// One file's identity by what it holds: two paths with the same key are the same bytes. A dataset
// may list one image under two folders (the demo world links query_drone's images to
// gallery_drone's), and work done per image is then done once per key.
#pragma once

#include <string>

namespace dul {

// "ino:<dev>:<inode>" for a file with several hard links (no read), else "sum:<size>:<FNV-1a 64
// of the bytes>"; the path itself when it cannot be opened. Links and copies of one file may get
// different keys (a copy has no shared inode): equal keys mean equal bytes, not the converse.
std::string file_content_key(const std::string& path);

}  // namespace dul
