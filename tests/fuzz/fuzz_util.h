// Helpers of the fuzz targets: the parsers read files, so each input is written to a scratch
// file first (under /dev/shm when it exists: no disk in the loop).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace dul::fuzz {

// A scratch folder of this process, made once.
const std::string& scratch_dir();
// Writes bytes to scratch_dir()/name and returns its path.
std::string write_scratch(const std::string& name, const uint8_t* data, size_t size);
// Splits an input at each "\n===\n" into up to `parts` pieces (the files of one model folder).
std::vector<std::string> split_parts(const uint8_t* data, size_t size, size_t parts);
// Splits an input into one model folder's files (scratch_dir()/folder/<name>); returns the folder.
std::string write_model_files(const uint8_t* data, size_t size, const std::string& folder,
                              const std::vector<std::string>& names);

}  // namespace dul::fuzz
