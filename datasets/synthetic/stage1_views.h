// Stage 1's own copy of each place's UAV views, rendered at a size structure from motion can use.
// The benchmarks' frames are large (University-1652 and SUES-200: 512 px) and the model resizes
// them; the demo world writes small frames to stay fast. COLMAP reconstructed no place of the
// demo's 96 px views ("No good initial image pair"), so `dul demo --colmap` renders the same
// cameras again at a larger size for stage 1 alone:
//
//   synthetic/<id>[/<h>]/views_<size>/<name>   same poses and file names as the benchmark images
#pragma once

#include <string>

namespace dul::synth {

// The folder name under a place's ground-truth folder.
std::string stage1_views_folder(int size);

// Renders every place's views of the world at `root` at `size` px (one ray per pixel), with the
// options its manifest recorded. A place whose folder exists is kept (each folder is written
// whole or not at all). Returns the number of views rendered.
int write_stage1_views(const std::string& root, int size, int jobs);

}  // namespace dul::synth
