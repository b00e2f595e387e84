#include "datasets/batch_loader.h"

#include "core/runtime/rng.h"

namespace dul {

std::vector<size_t> epoch_order(size_t n, uint64_t seed, int64_t epoch, bool shuffle, int rank, int world) {
  std::vector<size_t> all(n);
  for (size_t i = 0; i < n; ++i) all[i] = i;
  if (shuffle && n > 1) {
    Rng rng(derive_seed(seed, 0x0e0c, static_cast<uint64_t>(epoch)));
    for (size_t k = n - 1; k > 0; --k) std::swap(all[k], all[static_cast<size_t>(rng.next() % (k + 1))]);
  }
  if (world <= 1) return all;
  // Pad by repeating the head so every rank gets the same count, then stride.
  const size_t per_rank = (n + static_cast<size_t>(world) - 1) / static_cast<size_t>(world);
  for (size_t k = 0; all.size() < per_rank * static_cast<size_t>(world) && n > 0; ++k) all.push_back(all[k % n]);
  std::vector<size_t> mine;
  for (size_t k = static_cast<size_t>(rank); k < all.size(); k += static_cast<size_t>(world)) mine.push_back(all[k]);
  return mine;
}

}  // namespace dul
