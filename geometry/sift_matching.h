// Every pair of a place's views matched by their SIFT descriptors with LibTorch, by the rule of
// COLMAP's matcher: for each descriptor the largest dot product with the other view's, accepted
// when its angle acos(dot / 512^2) is at most max_distance and below max_ratio times the second
// largest's, and (cross_check) when the other view's descriptor picks it back by the same rule;
// a pair of fewer than min_matches keeps none. COLMAP's CPU matcher finds two neighbours in a
// FLANN kd-tree by L2 distance (approximately, and the quantised descriptors' lengths are not
// exactly 512, so L2's order is not quite the dot product's) and then applies the rule to their
// dot products; this computes the rule exactly, from one matrix product per pair of views
// (in blocks), read both ways. Descriptors are integers below 256, so every dot product is an
// integer below 2^24, exact in float32. COLMAP then verifies the matches (`colmap
// matches_importer --match_type raw`, geometry/colmap_runner.cc).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/colmap_database.h"

namespace dul {

struct SiftMatchRule {
  float max_ratio = 0.8F;     // COLMAP's SiftMatching.max_ratio
  float max_distance = 0.7F;  // SiftMatching.max_distance (radians)
  bool cross_check = true;    // SiftMatching.cross_check
  // COLMAP keeps no matches of a pair with fewer (SiftMatching.min_num_inliers in COLMAP 3.8,
  // TwoViewGeometry.min_num_inliers in 3.10).
  int min_matches = 15;
  // The dot products are computed in blocks of at most this many bytes (rows of the later view
  // against all of the earlier one's), one buffer reused for every block: a fresh 64 MB product
  // per pair would cost more in first-touch page faults than the product itself. Smaller blocks
  // are slower (bench/sift_match_bench: 2 MB 1.4x, 8 MB 1.2x the time of 32 MB on real place 00).
  int64_t block_bytes = int64_t{32} << 20;
};

// The matches of every pair (i < j) of `views` with at least min_matches, `views[i]` first.
// Views of no descriptors match nothing.
std::vector<PairMatches> match_every_pair(const std::vector<ViewDescriptors>& views, const SiftMatchRule& rule = {});

// COLMAP's raw match list (matches_importer --match_type raw): per pair a line "NAME1 NAME2",
// one "IDX1 IDX2" line per match, and an empty line.
void write_match_list(const std::string& path, const std::vector<PairMatches>& pairs);

}  // namespace dul
