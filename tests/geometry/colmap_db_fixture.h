// A COLMAP database holding only what the runner reads (images, two_view_geometries), written
// through SQLite as COLMAP writes it: for tests of the view groups without COLMAP.
#pragma once

#include <string>
#include <vector>

#include "geometry/colmap_database.h"

namespace dul::test {

// Image ids follow `names` from 1; each pair's inliers become its two_view_geometries rows.
void write_colmap_database(const std::string& path, const std::vector<std::string>& names,
                           const std::vector<VerifiedPair>& pairs);

}  // namespace dul::test
