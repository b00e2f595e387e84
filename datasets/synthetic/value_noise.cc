// The value noise and its fractal sum that the synthetic scene is textured with (scene.h).
#include <cmath>
#include <cstdint>

#include "core/runtime/rng.h"
#include "datasets/synthetic/scene.h"

namespace dul::synth {
namespace {

float lattice(int64_t x, int64_t y, uint64_t seed) {
  uint64_t h = splitmix64(seed ^ splitmix64(static_cast<uint64_t>(x) * 0x9E3779B1ULL + static_cast<uint64_t>(y)));
  return static_cast<float>(h >> 40) / static_cast<float>(1 << 24);
}

float smooth(float t) { return t * t * (3 - 2 * t); }

}  // namespace

float value_noise(double x, double y, uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const float tx = smooth(static_cast<float>(x - fx)), ty = smooth(static_cast<float>(y - fy));
  const float a = lattice(ix, iy, seed), b = lattice(ix + 1, iy, seed), c = lattice(ix, iy + 1, seed),
              d = lattice(ix + 1, iy + 1, seed);
  return (a * (1 - tx) + b * tx) * (1 - ty) + (c * (1 - tx) + d * tx) * ty;
}

float fbm(double x, double y, uint64_t seed, int octaves) {
  float sum = 0, amp = 0.5f, norm = 0;
  double f = 1;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * value_noise(x * f, y * f, seed + static_cast<uint64_t>(o) * 7919);
    norm += amp;
    amp *= 0.5f;
    f *= 2;
  }
  return sum / norm;
}

}  // namespace dul::synth
