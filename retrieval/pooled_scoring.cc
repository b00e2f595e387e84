#include "retrieval/pooled_scoring.h"

#include <algorithm>

#include <torch/torch.h>

#include "core/error.h"
#include "core/runtime/parallel.h"
#include "core/runtime/stopwatch.h"

namespace dul {

torch::Tensor pooled_scores(const torch::Tensor& query, int64_t vq, const torch::Tensor& gallery, int64_t vg) {
  const int64_t nq = query.size(0) / vq, ng = gallery.size(0) / vg;
  return torch::mm(query, gallery.t()).view({nq, vq, ng, vg}).amax({1, 3}).contiguous();
}

EvalReport evaluate_pooled(const torch::Tensor& query, int64_t vq, const std::vector<int64_t>& query_labels,
                           const torch::Tensor& gallery, int64_t vg, const std::vector<int64_t>& gallery_labels,
                           Protocol protocol, const ScoringOptions& o) {
  const auto t_start = SteadyClock::now();
  if (vq < 1 || vg < 1 || query.dim() != 2 || gallery.dim() != 2 ||
      query.size(0) != vq * static_cast<int64_t>(query_labels.size()) ||
      gallery.size(0) != vg * static_cast<int64_t>(gallery_labels.size()) || query.size(1) != gallery.size(1))
    throw Error("evaluate_pooled: " + std::to_string(query.size(0)) + " query rows for " +
                std::to_string(query_labels.size()) + " labels x " + std::to_string(vq) + " variants, " +
                std::to_string(gallery.size(0)) + " gallery rows for " + std::to_string(gallery_labels.size()) + " x " +
                std::to_string(vg));
  EvalReport r;
  r.backend = Backend::matmul;
  r.dim = query.size(1);
  r.threads = ranking_threads(o);
  r.device = "cpu";
  const LabelIndex labels = build_label_index(query_labels, gallery_labels, protocol);
  const torch::Tensor q = (o.normalize ? l2_normalize(query) : query.to(torch::kFloat)).contiguous();
  const torch::Tensor g = (o.normalize ? l2_normalize(gallery) : gallery.to(torch::kFloat)).contiguous();
  const int64_t nq = static_cast<int64_t>(query_labels.size()), ng = static_cast<int64_t>(gallery_labels.size());
  const int64_t chunk = std::max<int64_t>(1, query_chunk_rows(nq, ng * vq * vg, o));
  std::vector<QueryResult> results(static_cast<size_t>(nq));
  torch::NoGradGuard ng_guard;
  for (int64_t q0 = 0; q0 < nq; q0 += chunk) {
    const int64_t q1 = std::min(nq, q0 + chunk);
    const torch::Tensor s = pooled_scores(q.slice(0, q0 * vq, q1 * vq), vq, g, vg);
    const float* base = s.data_ptr<float>();
    parallel_for(q1 - q0, r.threads, [&](int64_t k) {
      const size_t qi = static_cast<size_t>(q0 + k);
      results[qi] = rank_by_counting(base + k * ng, ng, labels.labels.data(), labels.is_junk.data(), query_labels[qi],
                                     labels.goods(query_labels[qi]));
    });
  }
  r.metrics = reduce_results(std::move(results), labels, protocol);
  r.timings_s.emplace_back("total", seconds_since(t_start));
  return r;
}

}  // namespace dul
