#include "geometry/sift_matching.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>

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

// Each row's largest and second largest entries and the largest's column.
struct RowBest {
  std::vector<float> best, second;
  std::vector<int64_t> column;
  explicit RowBest(int64_t rows) : best(rows, 0), second(rows, 0), column(rows, -1) {}
};

// Writes the two largest entries of each row of `block` ([rows, n]) into `out` from row `row0`.
// (Every row needs them: a descriptor's largest product nearly always passes the distance test,
// so only the ratio test, which needs the second, rejects.)
void top_two(const at::Tensor& block, int64_t row0, RowBest& out) {
  const int64_t k = std::min<int64_t>(2, block.size(1));
  auto [values, columns] = block.topk(k, 1, /*largest=*/true, /*sorted=*/true);
  const auto v = values.accessor<float, 2>();
  const auto c = columns.accessor<int64_t, 2>();
  for (int64_t r = 0; r < block.size(0); ++r) {
    out.best[row0 + r] = v[r][0];
    out.second[row0 + r] = k > 1 ? v[r][1] : 0.0F;
    out.column[row0 + r] = c[r][0];
  }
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

// Each row of `a` against `b` (both [n, 128] float), whose rows are consecutive views of
// `widths` rows each: per view, the rows' two largest products. One product per block of a's
// rows against all of b.
std::vector<RowBest> best_per_view(const at::Tensor& a, const at::Tensor& b, const std::vector<int64_t>& widths,
                                   ProductBuffer& buf) {
  std::vector<RowBest> out(widths.size(), RowBest(a.size(0)));
  const int64_t step = std::min(a.size(0), buf.rows_per_block(b.size(0)));
  for (int64_t r0 = 0; r0 < a.size(0); r0 += step) {
    const int64_t rows = std::min(step, a.size(0) - r0);
    at::Tensor products = buf.block(rows, b.size(0));
    at::mm_out(products, a.narrow(0, r0, rows), b.t());
    int64_t offset = 0;
    for (size_t k = 0; k < widths.size(); ++k) {
      top_two(products.narrow(1, offset, widths[k]), r0, out[k]);
      offset += widths[k];
    }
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
    if (views[i].rows == 0) continue;
    // View i against all later views at once (the rows after its own).
    std::vector<size_t> later;
    std::vector<int64_t> widths;
    for (size_t j = i + 1; j < views.size(); ++j)
      if (views[j].rows > 0) later.push_back(j), widths.push_back(views[j].rows);
    if (later.empty()) continue;
    const int64_t n = desc[i].size(0);
    const std::vector<RowBest> rows =
        best_per_view(desc[i], all.narrow(0, start[i + 1], total - start[i + 1]), widths, buf);
    for (size_t k = 0; k < later.size(); ++k) {
      const size_t j = later[k];
      PairMatches pm{views[i].name, views[j].name, {}};
      std::vector<int64_t> from;  // rows of i that pass one way, in order
      for (int64_t r = 0; r < n; ++r)
        if (passes(rows[k].best[r], rows[k].second[r], rule)) from.push_back(r);
      if (!rule.cross_check) {
        for (const int64_t r : from)
          pm.matches.push_back({static_cast<uint32_t>(r), static_cast<uint32_t>(rows[k].column[r])});
      } else if (!from.empty()) {
        // The way back, for the columns picked: j's descriptor against every one of i's.
        std::vector<int64_t> picked;
        picked.reserve(from.size());
        for (const int64_t r : from) picked.push_back(rows[k].column[r]);
        std::sort(picked.begin(), picked.end());
        picked.erase(std::unique(picked.begin(), picked.end()), picked.end());
        const at::Tensor index = torch::from_blob(picked.data(), {static_cast<int64_t>(picked.size())}, torch::kLong);
        const RowBest back = best_per_view(desc[j].index_select(0, index), desc[i], {n}, buf)[0];
        for (const int64_t r : from) {
          const int64_t c = rows[k].column[r];
          const size_t p = std::lower_bound(picked.begin(), picked.end(), c) - picked.begin();
          if (back.column[p] == r && passes(back.best[p], back.second[p], rule))
            pm.matches.push_back({static_cast<uint32_t>(r), static_cast<uint32_t>(c)});
        }
      }
      if (!pm.matches.empty() && static_cast<int>(pm.matches.size()) >= rule.min_matches) out.push_back(std::move(pm));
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
