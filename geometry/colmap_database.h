// Read-only access to what a COLMAP database says about a place's views: which pairs of views
// share geometrically verified matches, and how many. The runner groups the views by it before
// the mapper runs, so a folder that mixes places is reported as such (geometry/colmap_runner.h).
#pragma once

#include <string>
#include <vector>

namespace dul {

struct VerifiedPair {
  std::string first, second;  // image names as the database holds them
  int inliers = 0;            // the pair's verified (two-view geometry) matches
};

// The database's verified pairs, by image name. Throws FormatError naming the file when it
// cannot be opened as a COLMAP database.
std::vector<VerifiedPair> read_verified_pairs(const std::string& database_path);

// Views joined by pairs of at least `min_inliers` verified matches (COLMAP's mapper ignores
// pairs below its Mapper.min_num_matches, 15), as groups: the largest first, names sorted
// within a group, ties by the first name. A view in no pair is a group of one.
std::vector<std::vector<std::string>> scene_groups(const std::vector<std::string>& views,
                                                   const std::vector<VerifiedPair>& pairs, int min_inliers);

}  // namespace dul
