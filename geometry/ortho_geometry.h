// Step 1 of the orthophoto pipeline (geometry/ortho_pipeline.h): the point cloud and its
// cameras, from what the input offers (a cloud, known poses with depth maps, or COLMAP).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "geometry/ortho_pipeline.h"

namespace dul {

struct OrthoGeometry {
  PointCloud cloud;
  std::vector<Eigen::Vector3d> centers, forwards;
  std::vector<std::string> names;  // each camera's image file name, in the order of centers
  Eigen::Vector3d first_right{1, 0, 0};
  bool metric = false;
  std::string source;
  colmap::Model known;  // known poses (poses_dir): usable by the fallback
  bool has_known = false;
  colmap::Model poses;         // the cameras of the cloud's frame, for the result
  nlohmann::json colmap_info;  // registered views and mapper attempts, when COLMAP ran
};

// `failure` set: the reconstruction failed (the caller takes the fallback). Timings of COLMAP go
// into `timings`, the depth fusion's report into `fusion_info`.
OrthoGeometry ortho_geometry(const RenderInput& in, const OrthoOptions& o, nlohmann::json& timings,
                             nlohmann::json& fusion_info, std::string& failure);

}  // namespace dul
