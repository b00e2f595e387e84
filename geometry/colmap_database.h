// What a COLMAP database says about a place's views: which pairs of views share geometrically
// verified matches, and how many (the runner groups the views by it before the mapper runs, so a
// folder that mixes places is reported as such, geometry/colmap_runner.h); each view's SIFT
// descriptors (matched by geometry/sift_matching.h); and the raw matches of COLMAP's own matcher
// (what that matching is checked against). One write: the pairs verified in copies of a database
// merged back into it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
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

// The pairs COLMAP has geometry for, verified or not (two_view_geometries' rows, 0 included).
size_t count_two_view_geometries(const std::string& database_path);

// One view's SIFT descriptors as COLMAP stores them: `rows` x 128 bytes, row-major, each row
// scaled so that its Euclidean length is about 512 (COLMAP's uint8 quantisation).
struct ViewDescriptors {
  std::string name;
  int rows = 0;
  std::vector<uint8_t> data;
};

// Every view's descriptors, in image_id order. Throws FormatError naming the file and the view
// when a descriptor is not 128 bytes wide or its blob's size disagrees with its rows.
std::vector<ViewDescriptors> read_descriptors(const std::string& database_path);

// Adds the raw matches and two-view geometries of each of `parts` to `into`, a part at a time.
// Each part is a copy of `into` (as the feature extractor left it) in which COLMAP's
// matches_importer verified a share of the pairs: COLMAP verifies an imported list on one
// thread, so the runner splits the list over the cores (geometry/colmap_runner.cc). Throws
// FormatError naming the file when one cannot be read or a pair is in two of them; that part
// adds nothing, the ones before it stay.
void merge_verified_parts(const std::string& into, const std::vector<std::string>& parts);

// One pair's matches: feature indices into `first`'s and `second`'s keypoints.
struct PairMatches {
  std::string first, second;
  std::vector<std::array<uint32_t, 2>> matches;
};

// The raw (not yet verified) matches COLMAP's matcher wrote, the lower image_id first.
std::vector<PairMatches> read_raw_matches(const std::string& database_path);

// Views joined by pairs of at least `min_inliers` verified matches (COLMAP's mapper ignores
// pairs below its Mapper.min_num_matches, 15), as groups: the largest first, names sorted
// within a group, ties by the first name. A view in no pair is a group of one.
std::vector<std::vector<std::string>> scene_groups(const std::vector<std::string>& views,
                                                   const std::vector<VerifiedPair>& pairs, int min_inliers);

}  // namespace dul
