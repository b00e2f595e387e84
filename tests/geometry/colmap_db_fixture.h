// A COLMAP database holding only what the runner reads and merges (images, matches,
// two_view_geometries, descriptors), written through SQLite as COLMAP writes it: for tests
// without COLMAP.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "geometry/colmap_database.h"

namespace dul::test {

// Image ids follow `names` from 1; each pair's inliers become its two_view_geometries rows (and
// each pair a matches row of no matches);
// each view of `descriptors` (named as in `names`) its descriptors row.
void write_colmap_database(const std::string& path, const std::vector<std::string>& names,
                           const std::vector<VerifiedPair>& pairs,
                           const std::vector<ViewDescriptors>& descriptors = {});

// A random descriptor as COLMAP stores SIFT's: 128 non-negative bytes, length about 512.
std::vector<uint8_t> random_sift_descriptor(std::mt19937& rng);

}  // namespace dul::test
