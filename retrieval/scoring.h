// The fast exact path: cosine scores by blocked matrix multiply (torch::mm on chunks of queries:
// LibTorch's threads on CPU, or CUDA when the descriptors are there), then per-query ranks by
// counting instead of sorting.
//
// Scores: cos(q, g) = (q . g) / (|q| |g|). The descriptors are never copied to be normalised: a
// chunk's raw inner products are scaled in place by the inverse norms of its queries (rows) and
// of the gallery (columns). (Normalising first, as the reference code does, rounds differently
// by about one float32 ulp; only near-ties could notice.)
//
// For a query with good items g_0..g_{m-1} (sorted by the ranking rule), the position of g_i
// after junk removal is i + #{non-junk, non-good items ranked before g_i}. Every item is
// compared once with the worst-ranked good (most fall behind it) and otherwise located among
// the m sorted goods by binary search: O(n log m) per query instead of O(n log n), and exact
// (CMC and AP). Ranking rule: descending score, exact ties by ascending gallery index. Junk
// items are scored but skipped, so the gallery needs no junk-free copy either.
//
// Memory: one reused buffer for a chunk of the score matrix (its rows follow from
// `memory_mib` or `chunk_queries`), plus a float32 copy of a chunk of queries when they are
// stored in another dtype or on another device.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <torch/types.h>

#include "core/config/fields.h"
#include "retrieval/eval_options.h"
#include "retrieval/metrics.h"

namespace dul {

// The first row of x holding a NaN or an infinite value, or -1. One pass (row sums; the rows
// whose sum is not finite are then checked element by element), no large temporary.
int64_t first_non_finite_row(const torch::Tensor& x);

// 1 / max(||row||_2, 1e-12), float32 [N], on x's device.
torch::Tensor inverse_norms(const torch::Tensor& x);
// Rows divided by max(||row||_2, 1e-12), float32 (a new tensor).
torch::Tensor l2_normalize(const torch::Tensor& x);

// The gallery as scored: float32 and contiguous (converted only when it is not), with the
// inverse norms of its rows when scores are cosines (undefined: raw inner products).
struct ScoredGallery {
  torch::Tensor x;
  torch::Tensor inv_norm;
  int64_t size() const { return x.size(0); }
};
ScoredGallery scored_gallery(const torch::Tensor& gallery, bool normalize);

// For the FAISS indexes: float32 CPU copy of the non-junk items (labels.kept), normalised
// when asked.
torch::Tensor junk_free_gallery(const torch::Tensor& gallery, const LabelIndex& labels, bool normalize);

int64_t query_chunk_rows(int64_t queries, int64_t gallery_rows, const ScoringOptions& o);
int ranking_threads(const ScoringOptions& o);

// fn(first_query, scores) for consecutive chunks of queries; scores is a contiguous CPU float32
// [rows, gallery.size()] tensor (a reused buffer: valid during the call). Queries are
// normalised when o.normalize, gallery columns when gallery.inv_norm is defined.
void for_each_score_chunk(const torch::Tensor& query, const ScoredGallery& gallery, const ScoringOptions& o,
                          const std::function<void(int64_t, const torch::Tensor&)>& fn);

// One query by counting. scores/labels/junk: the n gallery items; goods: indices of the good
// items (never junk).
QueryResult rank_by_counting(const float* scores, int64_t n, const int64_t* labels, const uint8_t* junk,
                             int64_t query_label, const std::vector<int64_t>& goods);

// Exact results of every query (or of `subset`, in its order, when given) over the whole
// gallery (labels.is_junk marks what is skipped).
std::vector<QueryResult> rank_queries(const torch::Tensor& query, const std::vector<int64_t>& query_labels,
                                      const ScoredGallery& gallery, const LabelIndex& labels, const ScoringOptions& o,
                                      const std::vector<int64_t>* subset = nullptr);

// Top-k lists, row-major [queries x k]; ids are row indices of the gallery that was searched
// (for the FAISS backends the junk-free one: positions in labels.kept), -1 where a backend
// returned fewer than k.
struct TopK {
  int64_t queries = 0;
  int64_t k = 0;
  std::vector<float> scores;
  std::vector<int64_t> ids;
};

// The exact top-k by the ranking rule (partial selection per query, no full sort).
TopK topk_matmul(const torch::Tensor& query, const ScoredGallery& gallery, int64_t k, const ScoringOptions& o);

// Re-orders every row by the ranking rule (backends may order exact ties differently).
void sort_topk_rows(TopK& t);

}  // namespace dul
