// A small, portable PRNG (splitmix64 seeding a xoshiro256**): the same seed gives the same
// world with any compiler or standard library, unlike std:: distributions.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace dul {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

class Rng {
 public:
  explicit Rng(uint64_t seed) {
    uint64_t s = seed;
    for (auto& v : s_) v = s = splitmix64(s);
  }
  uint64_t next() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // The generator's position, to checkpoint and restore a stream.
  std::array<uint64_t, 4> state() const { return {s_[0], s_[1], s_[2], s_[3]}; }
  void set_state(const std::array<uint64_t, 4>& s) {
    for (std::size_t i = 0; i < 4; ++i) s_[i] = s[i];
  }
  // Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // A standard normal draw (Box-Muller, one of the pair), as portable as the rest.
  double normal() {
    const double u = uniform(0, 1), v = uniform(0, 1);
    return std::sqrt(-2 * std::log(u > 0 ? u : 0x1.0p-53)) * std::cos(6.283185307179586 * v);
  }
  // Uniform integer in [lo, hi].
  int range(int lo, int hi) {
    if (hi <= lo) return lo;
    return lo + static_cast<int>(next() % static_cast<uint64_t>(hi - lo + 1));
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace dul

namespace dul {
// Seed of item `index` in stream `stream` of a run seeded `seed` (e.g. a sample of an epoch).
inline uint64_t derive_seed(uint64_t seed, uint64_t stream, uint64_t index) {
  return splitmix64(splitmix64(seed ^ 0xd1b54a32d192ed03ULL) + splitmix64(stream) * 31 + index);
}
}  // namespace dul
