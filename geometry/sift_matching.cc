#include "geometry/sift_matching.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/error.h"
#include "core/io/atomic_file.h"

namespace dul {
namespace {

// COLMAP's one-way test of a descriptor whose two largest dot products are `best` >= `second`
// (FindBestMatchesOneWay: non-positive products never count, and the comparisons are in float).
bool passes(float best, float second, const SiftMatchRule& rule) {
  constexpr float kNorm = 1.0F / (512.0F * 512.0F);  // descriptors are scaled to length 512
  if (best <= 0) return false;
  const float d1 = std::acos(std::min(kNorm * best, 1.0F));
  if (d1 > rule.max_distance) return false;
  const float d2 = std::acos(std::min(kNorm * std::max(second, 0.0F), 1.0F));
  return d1 < rule.max_ratio * d2;  // a tie (best == second) fails, as in COLMAP
}

// For each item (a row or a column of the products), its largest and second largest entries
// and the largest's index (the column of a row's, the row of a column's).
struct Best {
  std::vector<float> best, second;
  std::vector<int32_t> index;
  explicit Best(int64_t n)
      : best(n, -std::numeric_limits<float>::infinity()),
        second(n, -std::numeric_limits<float>::infinity()),
        index(n, -1) {}
};

// The running update of one item's two largest by entry v at index i. Branch-free, so that the
// loops below vectorise. On a tie for the largest the index stays the first's, which does not
// matter: a tie fails the ratio test.
inline void take(float v, int32_t i, float& best, float& second, int32_t& index) {
  index = v > best ? i : index;
  second = std::max(second, std::min(v, best));
  best = std::max(best, v);
}

// The two largest entries of each row of `block` ([rows, n], rows contiguous) and their column,
// into `out` from row `row0`. One pass over each row, in kLanes lanes merged at the row's end
// (torch's topk took 1.2 s of a real place's 3 s of matching for this). Every row needs them:
// a descriptor's largest product nearly always passes the distance test, so only the ratio
// test, which needs the second, rejects.
void rows_top_two(const at::Tensor& block, int64_t row0, Best& out) {
  const int64_t rows = block.size(0), cols = block.size(1), stride = block.stride(0);
  const float* base = block.data_ptr<float>();
  at::parallel_for(0, rows, 8, [&](int64_t begin, int64_t end) {
    constexpr int kLanes = 8;
    constexpr float kNone = -std::numeric_limits<float>::infinity();
    for (int64_t r = begin; r < end; ++r) {
      const float* row = base + r * stride;
      float best[kLanes], second[kLanes];
      int32_t index[kLanes];
      for (int l = 0; l < kLanes; ++l) best[l] = second[l] = kNone, index[l] = -1;
      int64_t j = 0;
      for (; j + kLanes <= cols; j += kLanes)
        for (int l = 0; l < kLanes; ++l) take(row[j + l], static_cast<int32_t>(j + l), best[l], second[l], index[l]);
      for (int l = 0; j < cols; ++j, ++l) take(row[j], static_cast<int32_t>(j), best[l], second[l], index[l]);
      int w = 0;
      for (int l = 1; l < kLanes; ++l)
        if (best[l] > best[w]) w = l;
      float runner_up = second[w];
      for (int l = 0; l < kLanes; ++l)
        if (l != w) runner_up = std::max({runner_up, best[l], second[l]});
      out.best[row0 + r] = best[w];
      out.second[row0 + r] = runner_up;
      out.index[row0 + r] = index[w];
    }
  });
}

// Folds the rows of `block` (rows row0.. of the products) into each column's running two largest
// and their row. Threads split the columns; each walks every row of its columns, a loop the
// compiler vectorises across them.
void columns_top_two(const at::Tensor& block, int64_t row0, Best& out) {
  const int64_t rows = block.size(0), cols = block.size(1), stride = block.stride(0);
  const float* base = block.data_ptr<float>();
  at::parallel_for(0, cols, 1024, [&](int64_t begin, int64_t end) {
    float* __restrict best = out.best.data();
    float* __restrict second = out.second.data();
    int32_t* __restrict index = out.index.data();
    for (int64_t r = 0; r < rows; ++r) {
      const float* __restrict row = base + r * stride;
      const auto i = static_cast<int32_t>(row0 + r);
      for (int64_t c = begin; c < end; ++c) take(row[c], i, best[c], second[c], index[c]);
    }
  });
}

// The buffer every block of dot products is written into, grown but never freed between
// blocks: the pages are touched once.
class ProductBuffer {
 public:
  explicit ProductBuffer(int64_t elements) : data_(torch::empty({std::max<int64_t>(elements, 1)})) {}
  // rows x cols of it, enlarged when a single row needs more.
  at::Tensor block(int64_t rows, int64_t cols) {
    if (rows * cols > data_.numel()) data_ = torch::empty({rows * cols});
    return data_.narrow(0, 0, rows * cols).view({rows, cols});
  }
  int64_t rows_per_block(int64_t cols) const {
    return std::max<int64_t>(1, data_.numel() / std::max<int64_t>(cols, 1));
  }

 private:
  at::Tensor data_;
};

// Both ways of one pair of views from one product: for each of i's descriptors its two largest
// products with j's (one way: the columns), and for each of j's its two largest with i's (the
// way back: the rows). The product is computed in blocks of j's rows against all of i's
// ([rows of j, n_i]), so each block holds whole rows, and the columns accumulate over the blocks.
struct PairBest {
  Best one_way;  // indexed by i's row; index: j's row
  Best back;     // indexed by j's row; index: i's row
};
PairBest pair_best(const at::Tensor& di, const at::Tensor& dj, ProductBuffer& buf) {
  PairBest out{Best(di.size(0)), Best(dj.size(0))};
  const int64_t step = std::min(dj.size(0), buf.rows_per_block(di.size(0)));
  for (int64_t r0 = 0; r0 < dj.size(0); r0 += step) {
    const int64_t rows = std::min(step, dj.size(0) - r0);
    at::Tensor products = buf.block(rows, di.size(0));
    at::mm_out(products, dj.narrow(0, r0, rows), di.t());
    rows_top_two(products, r0, out.back);
    columns_top_two(products, r0, out.one_way);
  }
  return out;
}

}  // namespace

std::vector<PairMatches> match_every_pair(const std::vector<ViewDescriptors>& views, const SiftMatchRule& rule) {
  torch::NoGradGuard no_grad;
  // Every view's descriptors as float rows of one tensor, view k from row start[k].
  std::vector<at::Tensor> parts;
  std::vector<int64_t> start;
  int64_t total = 0;
  for (const auto& v : views) {
    if (v.rows < 0 || v.data.size() != static_cast<size_t>(v.rows) * 128)
      throw Error("match_every_pair: " + v.name + " has " + std::to_string(v.data.size()) + " descriptor bytes for " +
                  std::to_string(v.rows) + " rows of 128");
    // from_blob does not own the bytes; the float copy that cat makes does.
    parts.push_back(torch::from_blob(const_cast<uint8_t*>(v.data.data()), {v.rows, 128}, torch::kUInt8));
    start.push_back(total);
    total += v.rows;
  }
  if (views.size() < 2) return {};
  const at::Tensor all = torch::cat(parts, 0).to(torch::kFloat);
  std::vector<at::Tensor> desc;
  desc.reserve(views.size());
  for (size_t k = 0; k < views.size(); ++k) desc.push_back(all.narrow(0, start[k], views[k].rows));
  ProductBuffer buf(rule.block_bytes / static_cast<int64_t>(sizeof(float)));
  std::vector<PairMatches> out;
  for (size_t i = 0; i + 1 < views.size(); ++i) {
    for (size_t j = i + 1; j < views.size(); ++j) {
      if (views[i].rows == 0 || views[j].rows == 0) continue;
      const PairBest best = pair_best(desc[i], desc[j], buf);
      PairMatches pm{views[i].name, views[j].name, {}};
      for (int64_t r = 0; r < desc[i].size(0); ++r) {
        if (!passes(best.one_way.best[r], best.one_way.second[r], rule)) continue;
        const int32_t c = best.one_way.index[r];
        // The way back: j's descriptor c picks i's descriptor r by the same rule.
        if (rule.cross_check && (best.back.index[c] != r || !passes(best.back.best[c], best.back.second[c], rule)))
          continue;
        pm.matches.push_back({static_cast<uint32_t>(r), static_cast<uint32_t>(c)});
      }
      if (static_cast<int>(pm.matches.size()) >= std::max(rule.min_matches, 1)) out.push_back(std::move(pm));
    }
  }
  return out;
}

void write_match_list(const std::string& path, const std::vector<PairMatches>& pairs) {
  std::string text;
  for (const auto& p : pairs) {
    text += p.first + " " + p.second + "\n";
    for (const auto& m : p.matches) text += std::to_string(m[0]) + " " + std::to_string(m[1]) + "\n";
    text += "\n";
  }
  write_file_atomic(path, text);
}

}  // namespace dul
