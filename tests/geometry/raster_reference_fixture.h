// The layered rasteriser as it was before its rows were processed in bands (commit f87519c):
// the reference that the banded one must match bit for bit.
#pragma once

#include "geometry/layered_raster.h"

namespace dul::test {

LayerImages reference_rasterize_layers(const std::vector<Eigen::Vector3f>& uvh,
                                       const std::vector<std::array<uint8_t, 3>>& rgb, const OrthoGrid& grid,
                                       const RasterOptions& o);

}  // namespace dul::test
