// A synthetic world of one training place whose views COLMAP reconstructs (256 px, one orbit at
// 100 m and 50 degrees of pitch, ground texture fine enough for SIFT): for the tests that run
// COLMAP for real.
#pragma once

#include <string>

#include "datasets/synthetic/world.h"

namespace dul::test {

// Writes the world into `root` with `views` views on the orbit; its options (for world_ids).
synth::SynthOptions write_colmap_world(const std::string& root, int views);

}  // namespace dul::test
