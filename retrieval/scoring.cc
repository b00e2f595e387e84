#include "retrieval/scoring.h"

#include <algorithm>
#include <numeric>

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include "core/error.h"
#include "core/runtime/parallel.h"

namespace dul {
namespace {

// Ranked before: higher score, or the same score and a lower index.
inline bool before(float sa, int64_t ia, float sb, int64_t ib) { return sa > sb || (sa == sb && ia < ib); }

// How many of the n keys (sorted in ranking order) are ranked before (s, i): a lower bound
// without branches on the comparison, which is random for every gallery item between the goods
// (measured: most of rank_by_counting's time went to mispredicted branches in std::lower_bound).
// The loop runs ceil(log2 n) times whatever the data; `ahead_of` is computed with bitwise
// operators, so the compiler selects (cmov) instead of branching.
inline size_t keys_before(const float* ks, const int64_t* ki, size_t n, float s, int64_t i) {
  auto ahead_of = [&](size_t k) {
    return static_cast<size_t>(static_cast<unsigned>(ks[k] > s) |
                               (static_cast<unsigned>(ks[k] == s) & static_cast<unsigned>(ki[k] < i)));
  };
  size_t base = 0;
  while (n > 1) {
    const size_t half = n / 2;
    base += ahead_of(base + half - 1) * half;
    n -= half;
  }
  return base + ahead_of(base);
}

// Runs fn(i) for i in [0, n) on `threads` workers, handing out blocks of consecutive items.
void parallel_blocks(int64_t n, int threads, const std::function<void(int64_t)>& fn) {
  if (threads <= 1 || n <= 1) {
    for (int64_t i = 0; i < n; ++i) fn(i);
    return;
  }
  const int64_t block = std::max<int64_t>(1, n / (int64_t{threads} * 8));
  const int64_t blocks = (n + block - 1) / block;
  parallel_for(blocks, threads, [&](int64_t b) {
    const int64_t end = std::min(n, (b + 1) * block);
    for (int64_t i = b * block; i < end; ++i) fn(i);
  });
}

}  // namespace

int64_t first_non_finite_row(const torch::Tensor& x) {
  torch::NoGradGuard no_grad;
  // A NaN or an infinity makes its row's sum non-finite; so can an overflow of finite values,
  // hence the exact check of the flagged rows.
  const torch::Tensor flagged = torch::logical_not(torch::isfinite(x.sum(1))).nonzero();
  for (int64_t i = 0; i < flagged.size(0); ++i) {
    const int64_t row = flagged[i][0].item<int64_t>();
    if (!torch::isfinite(x[row]).all().item<bool>()) return row;
  }
  return -1;
}

torch::Tensor inverse_norms(const torch::Tensor& x) {
  return x.to(torch::kFloat).norm(2, {1}).clamp_min(1e-12).reciprocal();
}

torch::Tensor l2_normalize(const torch::Tensor& x) {
  torch::Tensor f = x.to(torch::kFloat);
  return f / f.norm(2, {1}, /*keepdim=*/true).clamp_min(1e-12);
}

ScoredGallery scored_gallery(const torch::Tensor& gallery, bool normalize) {
  ScoredGallery g;
  g.x = gallery.to(torch::kFloat).contiguous();  // no copy when it already is
  if (normalize) g.inv_norm = inverse_norms(g.x);
  return g;
}

torch::Tensor junk_free_gallery(const torch::Tensor& gallery, const LabelIndex& labels, bool normalize) {
  torch::NoGradGuard no_grad;
  torch::Tensor g = gallery.to(torch::kCPU);
  if (static_cast<int64_t>(labels.kept.size()) != g.size(0))
    g = g.index_select(0, torch::tensor(labels.kept, torch::kLong));
  g = g.to(torch::kFloat).contiguous();
  if (!normalize) return g;  // the caller's memory when nothing had to change (FAISS copies it)
  if (g.data_ptr() == gallery.data_ptr()) return l2_normalize(g);  // never modify the caller's tensor
  return g.div_(g.norm(2, {1}, true).clamp_min(1e-12));
}

int64_t query_chunk_rows(int64_t queries, int64_t gallery_rows, const ScoringOptions& o) {
  int64_t rows = o.chunk_queries;
  if (rows <= 0) rows = (o.memory_mib << 20) / (4 * std::max<int64_t>(gallery_rows, 1));
  return std::clamp<int64_t>(rows, 1, std::max<int64_t>(queries, 1));
}

int ranking_threads(const ScoringOptions& o) { return o.threads > 0 ? o.threads : std::max(1, at::get_num_threads()); }

void for_each_score_chunk(const torch::Tensor& query, const ScoredGallery& gallery, const ScoringOptions& o,
                          const std::function<void(int64_t, const torch::Tensor&)>& fn) {
  torch::NoGradGuard no_grad;
  const int64_t nq = query.size(0), n = gallery.size();
  const int64_t rows = query_chunk_rows(nq, n, o);
  const c10::Device dev = gallery.x.device();
  const torch::Tensor gt = gallery.x.t();
  const torch::Tensor col_scale = gallery.inv_norm.defined() ? gallery.inv_norm.unsqueeze(0) : torch::Tensor();
  // One buffer for every chunk (fresh large allocations cost page faults on every chunk).
  torch::Tensor buf = torch::empty({rows, n}, torch::TensorOptions().dtype(torch::kFloat).device(dev));
  torch::Tensor host;
  if (!dev.is_cpu()) host = torch::empty({rows, n}, torch::TensorOptions().dtype(torch::kFloat).pinned_memory(true));
  for (int64_t q0 = 0; q0 < nq; q0 += rows) {
    const int64_t q1 = std::min(nq, q0 + rows);
    const torch::Tensor qc = query.slice(0, q0, q1).to(dev, torch::kFloat);
    torch::Tensor s = buf.narrow(0, 0, q1 - q0);
    torch::mm_out(s, qc, gt);
    if (o.normalize) s.mul_(inverse_norms(qc).unsqueeze(1));
    if (col_scale.defined()) s.mul_(col_scale);
    if (dev.is_cpu()) {
      fn(q0, s);
    } else {
      torch::Tensor h = host.narrow(0, 0, q1 - q0);
      h.copy_(s);
      fn(q0, h);
    }
  }
}

QueryResult rank_by_counting(const float* s, int64_t n, const int64_t* labels, const uint8_t* junk, int64_t query_label,
                             const std::vector<int64_t>& goods) {
  const size_t ng = goods.size();
  if (ng == 0) return {};
  // The goods in ranking order.
  std::vector<std::pair<float, int64_t>> keys(ng);
  for (size_t i = 0; i < ng; ++i) keys[i] = {s[goods[i]], goods[i]};
  std::sort(keys.begin(), keys.end(),
            [](const auto& a, const auto& b) { return before(a.first, a.second, b.first, b.second); });
  std::vector<float> ks(ng);
  std::vector<int64_t> ki(ng);
  for (size_t i = 0; i < ng; ++i) ks[i] = keys[i].first, ki[i] = keys[i].second;
  const float ws = ks.back();
  const int64_t wi = ki.back();
  // ahead[p]: items that precede goods p..ng-1 but not goods 0..p-1.
  std::vector<int64_t> ahead(ng, 0);
  for (int64_t j = 0; j < n; ++j) {
    const float sj = s[j];
    if (sj < ws || (sj == ws && j > wi)) continue;      // behind every good item
    if (junk[j] || labels[j] == query_label) continue;  // removed, or a good item itself
    ++ahead[ng > 1 ? keys_before(ks.data(), ki.data(), ng, sj, j) : 0];
  }
  std::vector<int64_t> rows(ng);
  int64_t cum = 0;
  for (size_t i = 0; i < ng; ++i) {
    cum += ahead[i];
    rows[i] = static_cast<int64_t>(i) + cum;
  }
  return query_result(rows);
}

std::vector<QueryResult> rank_queries(const torch::Tensor& query, const std::vector<int64_t>& query_labels,
                                      const ScoredGallery& gallery, const LabelIndex& labels, const ScoringOptions& o,
                                      const std::vector<int64_t>* subset) {
  if (gallery.size() != labels.gallery_size)
    throw Error("rank_queries: " + std::to_string(gallery.size()) + " gallery rows but " +
                std::to_string(labels.gallery_size) + " labels");
  torch::Tensor q = query;
  std::vector<int64_t> ql = query_labels;
  if (subset) {
    q = query.index_select(0, torch::tensor(*subset, torch::kLong).to(query.device()));
    ql.clear();
    for (int64_t i : *subset) ql.push_back(query_labels[static_cast<size_t>(i)]);
  }
  const int64_t nq = q.size(0), n = gallery.size();
  std::vector<QueryResult> out(static_cast<size_t>(nq));
  const int threads = ranking_threads(o);
  for_each_score_chunk(q, gallery, o, [&](int64_t q0, const torch::Tensor& scores) {
    const float* base = scores.data_ptr<float>();
    parallel_blocks(scores.size(0), threads, [&](int64_t r) {
      const size_t qi = static_cast<size_t>(q0 + r);
      out[qi] =
          rank_by_counting(base + r * n, n, labels.labels.data(), labels.is_junk.data(), ql[qi], labels.goods(ql[qi]));
    });
  });
  return out;
}

TopK topk_matmul(const torch::Tensor& query, const ScoredGallery& gallery, int64_t k, const ScoringOptions& o) {
  const int64_t nq = query.size(0), n = gallery.size();
  TopK t;
  t.queries = nq;
  t.k = k;
  t.scores.assign(static_cast<size_t>(nq * k), 0.0f);
  t.ids.assign(static_cast<size_t>(nq * k), -1);
  const int64_t kk = std::min(k, n);
  const int threads = ranking_threads(o);
  for_each_score_chunk(query, gallery, o, [&](int64_t q0, const torch::Tensor& scores) {
    const float* base = scores.data_ptr<float>();
    parallel_blocks(scores.size(0), threads, [&](int64_t r) {
      const float* s = base + r * n;
      std::vector<int64_t> idx(static_cast<size_t>(n));
      std::iota(idx.begin(), idx.end(), 0);
      std::partial_sort(idx.begin(), idx.begin() + kk, idx.end(),
                        [s](int64_t a, int64_t b) { return before(s[a], a, s[b], b); });
      const size_t row = static_cast<size_t>((q0 + r) * k);
      for (int64_t i = 0; i < kk; ++i) {
        t.ids[row + static_cast<size_t>(i)] = idx[static_cast<size_t>(i)];
        t.scores[row + static_cast<size_t>(i)] = s[idx[static_cast<size_t>(i)]];
      }
    });
  });
  return t;
}

void sort_topk_rows(TopK& t) {
  std::vector<std::pair<float, int64_t>> row;
  for (int64_t q = 0; q < t.queries; ++q) {
    const size_t off = static_cast<size_t>(q * t.k);
    row.clear();
    for (int64_t i = 0; i < t.k; ++i)
      if (t.ids[off + static_cast<size_t>(i)] >= 0)
        row.emplace_back(t.scores[off + static_cast<size_t>(i)], t.ids[off + static_cast<size_t>(i)]);
    std::sort(row.begin(), row.end(),
              [](const auto& a, const auto& b) { return before(a.first, a.second, b.first, b.second); });
    for (int64_t i = 0; i < t.k; ++i) {
      const bool have = static_cast<size_t>(i) < row.size();
      t.scores[off + static_cast<size_t>(i)] = have ? row[static_cast<size_t>(i)].first : 0.0f;
      t.ids[off + static_cast<size_t>(i)] = have ? row[static_cast<size_t>(i)].second : -1;
    }
  }
}

}  // namespace dul
