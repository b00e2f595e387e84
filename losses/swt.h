// The 2-D stationary (undecimated, "a trous") wavelet transform and its inverse, per channel,
// with torch conv2d: level j (1-based) filters the previous approximation with the level-1
// filters upsampled by 2^(j-1) (dilated convolution), without decimation, so every band keeps the
// input's size and the transform commutes with (circular) shifts.
//
// Conventions
// - Filters are orthonormal (sum of lo = sqrt 2, sum of squares = 1): Haar lo = [1, 1] / sqrt 2,
//   hi = [1, -1] / sqrt 2; db2 lo = [1 + r3, 3 + r3, 3 - r3, 1 - r3] / (4 sqrt 2) with r3 = sqrt 3,
//   hi[k] = (-1)^k lo[K-1-k]. (These are PyWavelets' rec_lo / rec_hi.)
// - A band is a correlation: c[n] = sum_k f[k] x[(n + k d) mod N], d = 2^(j-1), separably along
//   height and width. Boundaries are periodic (circular padding), as in PyWavelets' swt2, so
//   the transform is exactly invertible and shift-equivariant: swt2(roll(x)) = roll(swt2(x)).
// - Bands as in PyWavelets' (cH, cV, cD): lh = high-pass along the height and low-pass along the
//   width (horizontal edges), hl = low along the height, high along the width (vertical edges),
//   hh = high-pass along both.
// - With orthonormal filters each level is a tight frame with bound 4 (2-D), so the inverse of a
//   level is a quarter of its adjoint: a_(j-1) = 1/4 sum_b adjoint_b(c_b). The coefficients'
//   scale grows by 2 per level on smooth content (the low-pass has DC gain 2 in 2-D).
#pragma once

#include <vector>

#include <torch/types.h>

#include "core/config/fields.h"
#include "losses/swt_options.h"

namespace dul {

struct WaveletFilters {
  std::vector<double> lo, hi;  // analysis filters, applied as correlations
};
const WaveletFilters& wavelet_filters(Wavelet w);

struct SwtDetails {
  torch::Tensor lh, hl, hh;  // each [B, C, H, W]
};

struct SwtCoeffs {
  std::vector<SwtDetails> details;  // details[0]: level 1 (finest)
  torch::Tensor approx;             // the last level's approximation (LL), [B, C, H, W]
};

// x: [B, C, H, W] (any float dtype, any device); levels >= 1. Any H, W >= 1 (the periodic
// extension wraps as often as the dilated filter needs).
SwtCoeffs swt2(const torch::Tensor& x, Wavelet w, int levels);
// The exact inverse of swt2 (up to rounding).
torch::Tensor iswt2(const SwtCoeffs& c, Wavelet w);

// Circular padding by any amounts (also larger than the size): [.., H, W] -> [.., t+H+b, l+W+r].
torch::Tensor circular_pad2d(const torch::Tensor& x, int64_t top, int64_t bottom, int64_t left, int64_t right);

}  // namespace dul
