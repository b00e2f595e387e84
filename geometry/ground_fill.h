// Holes the cloud left, filled with the ground as the views see it: each hole pixel of the
// orthophoto is taken as a point on the fitted ground plane and given the colour of the view
// that sees it most steeply (the least lean of whatever stands on it). Without dense stereo,
// COLMAP's sparse points miss most of the untextured ground (roads, lawns, car parks), which the
// views see plainly; inpainting would invent it. What stands above the plane and was not
// reconstructed lands displaced (by its height over the tangent of the view's elevation): the
// steepest view keeps that displacement smallest. Occlusion is not tested.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/formats/colmap_model.h"
#include "geometry/ground_plane.h"
#include "geometry/layered_raster.h"

namespace dul {

struct GroundFillReport {
  int64_t filled = 0;      // hole pixels given a view's colour
  int64_t holes_left = 0;  // hole pixels no view sees at the elevation asked for
  int views = 0;           // views that filled at least one pixel
};

// `image` (CV_8UC3 BGR) and `holes` (CV_8U, 255 = hole) on `grid`, whose plane coordinates
// (metres) are the model's times `pre`, then `plane.to_plane(...)`, then times `post` (as
// ortho_pipeline.cc puts them). `images`: the views' files, matched to `poses` by file name.
// Views below `min_elevation_deg` over the point fill nothing there.
GroundFillReport fill_holes_from_ground_plane(cv::Mat& image, cv::Mat& holes, const OrthoGrid& grid,
                                              const GroundPlane& plane, double pre, double post,
                                              const colmap::Model& poses, const std::vector<std::string>& images,
                                              double min_elevation_deg);

}  // namespace dul
