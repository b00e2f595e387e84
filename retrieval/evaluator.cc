#include "retrieval/evaluator.h"

#include <algorithm>
#include <chrono>

#include <fmt/format.h>
#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/runtime/stopwatch.h"
#include "retrieval/topk_metrics.h"

namespace dul {
namespace {

void check_matrix(const torch::Tensor& x, const char* what, bool check_finite) {
  if (!x.defined()) throw Error(std::string(what) + ": undefined tensor");
  if (x.dim() != 2) throw Error(fmt::format("{}: expected a 2-D [N, D] array, got {} dimensions", what, x.dim()));
  if (x.size(0) < 1 || x.size(1) < 1)
    throw Error(fmt::format("{}: empty array of shape [{}, {}]", what, x.size(0), x.size(1)));
  if (!x.is_floating_point())
    throw Error(fmt::format("{}: expected floating-point descriptors, got {}", what, c10::toString(x.scalar_type())));
  if (!check_finite) return;
  const int64_t row = first_non_finite_row(x);
  if (row >= 0) throw Error(fmt::format("{}: row {} holds a NaN or infinite value", what, row));
}

FaissIndexKind faiss_kind(Backend b) {
  return b == Backend::faiss_ivf    ? FaissIndexKind::ivf
         : b == Backend::faiss_hnsw ? FaissIndexKind::hnsw
                                    : FaissIndexKind::flat;
}

}  // namespace

const char* backend_name(Backend b) {
  for (const auto& [n, v] : enum_table(Backend{}))
    if (v == b) return n;
  return "?";
}

Backend parse_backend(const std::string& name) {
  for (const auto& [n, v] : enum_table(Backend{}))
    if (name == n) return v;
  throw Error("unknown backend '" + name + "'; choices: matmul, faiss_flat, faiss_ivf, faiss_hnsw");
}

void check_eval_inputs(const torch::Tensor& query, size_t query_labels, const torch::Tensor& gallery,
                       size_t gallery_labels, bool check_finite) {
  check_matrix(query, "query descriptors", check_finite);
  check_matrix(gallery, "gallery descriptors", check_finite);
  if (query.size(1) != gallery.size(1))
    throw Error(
        fmt::format("query descriptors have {} dimensions but gallery descriptors {}", query.size(1), gallery.size(1)));
  if (static_cast<int64_t>(query_labels) != query.size(0))
    throw Error(fmt::format("{} query labels for {} query descriptors", query_labels, query.size(0)));
  if (static_cast<int64_t>(gallery_labels) != gallery.size(0))
    throw Error(fmt::format("{} gallery labels for {} gallery descriptors", gallery_labels, gallery.size(0)));
}

int64_t auto_topk(const LabelIndex& labels, const std::vector<int64_t>& query_labels) {
  const int64_t want =
      std::max<int64_t>({100, top1_percent_index(labels.gallery_size) + 1, 2 * labels.max_goods(query_labels)});
  return std::max<int64_t>(1, std::min<int64_t>(want, static_cast<int64_t>(labels.kept.size())));
}

EvalReport evaluate(const torch::Tensor& query, const std::vector<int64_t>& query_labels, const torch::Tensor& gallery,
                    const std::vector<int64_t>& gallery_labels, Protocol protocol, const EvalOptions& o) {
  const auto t_start = SteadyClock::now();
  check_eval_inputs(query, query_labels.size(), gallery, gallery_labels.size(), o.check_finite);
  EvalReport r;
  r.backend = o.backend;
  r.dim = query.size(1);
  r.threads = ranking_threads(o.scoring);
  r.device = gallery.device().str();

  r.timings_s.emplace_back("check", seconds_since(t_start));
  auto t0 = SteadyClock::now();
  const LabelIndex labels = build_label_index(query_labels, gallery_labels, protocol);
  const ScoredGallery scored = scored_gallery(gallery, o.scoring.normalize);
  r.timings_s.emplace_back("prepare", seconds_since(t0));

  std::vector<QueryResult> results;
  if (o.backend == Backend::matmul) {
    t0 = SteadyClock::now();
    results = rank_queries(query, query_labels, scored, labels, o.scoring);
    r.timings_s.emplace_back("score_and_rank", seconds_since(t0));
  } else if (labels.kept.empty()) {
    results.assign(query_labels.size(), QueryResult{});  // nothing but junk: no query has a good item
  } else {
    r.k = o.k > 0 ? std::min<int64_t>(o.k, static_cast<int64_t>(labels.kept.size())) : auto_topk(labels, query_labels);
    t0 = SteadyClock::now();
    const torch::Tensor kept = junk_free_gallery(gallery, labels, o.scoring.normalize);
    r.timings_s.emplace_back("junk_free_copy", seconds_since(t0));
    FaissTimings ft;
    const TopK lists = faiss_search(faiss_kind(o.backend), query, kept, r.k, o.faiss, o.scoring, &ft);
    r.timings_s.emplace_back("index_build", ft.build_s);
    r.timings_s.emplace_back("search", ft.search_s);
    t0 = SteadyClock::now();
    std::vector<int64_t> incomplete;
    results = results_from_topk(lists, query_labels, labels, &incomplete);
    r.incomplete_queries = static_cast<int64_t>(incomplete.size());
    if (o.beyond_k == BeyondK::rescore && !incomplete.empty()) {
      std::vector<QueryResult> exact = rank_queries(query, query_labels, scored, labels, o.scoring, &incomplete);
      for (size_t i = 0; i < incomplete.size(); ++i) results[static_cast<size_t>(incomplete[i])] = exact[i];
      r.rescored_queries = r.incomplete_queries;
    }
    r.timings_s.emplace_back("metrics_from_lists", seconds_since(t0));
    if (o.backend != Backend::faiss_flat && o.index_recall) {
      t0 = SteadyClock::now();
      r.index_recall = topk_recall(lists, topk_matmul(query, ScoredGallery{kept, {}}, r.k, o.scoring));
      r.timings_s.emplace_back("index_recall", seconds_since(t0));
    }
  }
  t0 = SteadyClock::now();
  r.metrics = reduce_results(std::move(results), labels, protocol);
  r.timings_s.emplace_back("reduce", seconds_since(t0));
  r.timings_s.emplace_back("total", seconds_since(t_start));
  return r;
}

nlohmann::json report_json(const EvalReport& r) {
  const RetrievalMetrics& m = r.metrics;
  nlohmann::json j;
  j["R@1"] = m.r1;
  j["R@5"] = m.r5;
  j["R@10"] = m.r10;
  j["R@top1"] = m.r_top1;
  j["AP"] = m.ap;
  j["protocol"] = m.protocol;
  j["backend"] = r.own_scoring ? "the metric's own" : backend_name(r.backend);
  j["queries"] = m.queries;
  j["queries_with_positives"] = m.valid_queries;
  j["gallery"] = m.gallery;
  j["gallery_junk"] = m.gallery_junk;
  j["dim"] = r.dim;
  j["top1_index"] = m.top1_index;  // R@top1 = CMC[top1_index], i.e. recall@(top1_index + 1)
  j["top1_recall_at"] = m.top1_index + 1;
  j["tie_rule"] = "descending score, ties by ascending gallery index";
  j["threads"] = r.threads;
  j["device"] = r.device;
  if (!r.own_scoring && r.backend != Backend::matmul) {
    j["k"] = r.k;
    j["incomplete_queries"] = r.incomplete_queries;
    j["rescored_queries"] = r.rescored_queries;
    if (r.index_recall >= 0) j["index_recall_at_k"] = r.index_recall;
  }
  nlohmann::json cmc = nlohmann::json::array();
  for (size_t i = 0; i < std::min<size_t>(m.cmc.size(), 20); ++i) cmc.push_back(100.0 * m.cmc[i]);
  j["cmc_first_20"] = cmc;
  nlohmann::json t = nlohmann::json::object();
  for (const auto& [name, s] : r.timings_s) t[name] = s;
  j["timings_s"] = t;
  return j;
}

std::string report_table(const EvalReport& r) {
  const RetrievalMetrics& m = r.metrics;
  std::string s;
  s += fmt::format("protocol {}{}, backend {}", m.protocol, m.junk_rule.empty() ? "" : " (" + m.junk_rule + ")",
                   r.own_scoring ? "the metric's own" : backend_name(r.backend));
  const bool faiss = !r.own_scoring && r.backend != Backend::matmul;
  if (faiss) s += fmt::format(", k {}", r.k);
  s += "\n";
  s += fmt::format("queries {} ({} with a positive), gallery {} ({} junk), dim {}\n", m.queries, m.valid_queries,
                   m.gallery, m.gallery_junk, r.dim);
  s += fmt::format("{:>8} {:>8} {:>8} {:>8} {:>8}\n", "R@1", "R@5", "R@10", "R@top1%", "AP");
  s += fmt::format("{:>8.2f} {:>8.2f} {:>8.2f} {:>8.2f} {:>8.2f}\n", m.r1, m.r5, m.r10, m.r_top1, m.ap);
  s += fmt::format("R@top1% reads CMC[{}] (recall@{} of a {}-item gallery)\n", m.top1_index, m.top1_index + 1,
                   m.gallery);
  if (faiss) {
    if (r.incomplete_queries == 0)
      s += fmt::format("every query's positives were within its top {}\n", r.k);
    else
      s += fmt::format(
          "{} of {} queries had positives beyond k ({})\n", r.incomplete_queries, m.queries,
          r.rescored_queries ? "re-scored exactly" : "approximated: their AP and CMC beyond k are optimistic");
    if (r.index_recall >= 0) s += fmt::format("index recall@{} against exact search: {:.4f}\n", r.k, r.index_recall);
  }
  s += "time:";
  for (size_t i = 0; i < r.timings_s.size(); ++i)
    s += fmt::format("{} {} {:.3f} s", i ? "," : "", r.timings_s[i].first, r.timings_s[i].second);
  s += "\n";
  return s;
}

}  // namespace dul
