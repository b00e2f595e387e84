// The benchmarks' retrieval metrics (docs/evaluation.md, ../shared/docs/eval-protocols.md):
// CMC (R@1, R@5, R@10, R@top1%) and AP, exactly as University-1652's and SUES-200's reference
// code computes them, under either protocol:
//
//   official    junk = gallery items labelled -1
//   sample4geo  junk = items labelled -1 and every item whose label no query has
//
// Both junk rules depend on the gallery only (never on the query), so every backend removes the
// junk items once, up front; positions after junk removal are then plain positions in the
// remaining gallery. Ranking: descending score, exact ties broken by ascending gallery index.
//
// This header holds what every backend shares: the label bookkeeping, the per-query result
// (first good position and AP, from the ascending positions of the good items) and the
// reduction to the reported numbers. The `metric` plugin family is retrieval/metric_family.h.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include <torch/types.h>

#include "core/config/fields.h"
#include "retrieval/eval_options.h"

namespace dul {

const char* protocol_name(Protocol p);
Protocol parse_protocol(const std::string& name);  // throws Error naming the choices

// Python 3's round(0.01 * n) (half to even): the 0-based CMC index reported as R@top1%.
// 951 -> 10, 51355 -> 514, 200 -> 2, 10000 -> 100.
int64_t top1_percent_index(int64_t gallery_size);

// Which gallery items are junk and, per label, which items are good.
struct LabelIndex {
  int64_t gallery_size = 0;          // the original gallery length (CMC's length)
  std::vector<int64_t> labels;       // every gallery item's label
  std::vector<uint8_t> is_junk;      // every gallery item: 1 when the protocol removes it
  std::vector<int64_t> kept;         // original indices of the non-junk items, ascending
  std::vector<int64_t> kept_labels;  // their labels
  // label -> original indices (ascending) of the non-junk items with that label.
  std::unordered_map<int64_t, std::vector<int64_t>> by_label;
  int64_t junk() const { return gallery_size - static_cast<int64_t>(kept.size()); }
  // Original indices of the good items of a query with this label (empty for -1 or none).
  const std::vector<int64_t>& goods(int64_t query_label) const;
  int64_t max_goods(const std::vector<int64_t>& query_labels) const;
};
LabelIndex build_label_index(const std::vector<int64_t>& query_labels, const std::vector<int64_t>& gallery_labels,
                             Protocol protocol);

// One query's outcome. first = 0-based position (after junk removal) of its best-ranked good
// item, or -1 when it has none (the reference's cmc[0] = -1: skipped, but still counted in the
// denominator).
struct QueryResult {
  int64_t first = -1;
  double ap = 0;
};

// From the ascending 0-based positions (after junk removal) of ALL of a query's good items:
// first = rows_good[0]; ap = sum_i (1/ngood) (old_precision_i + precision_i) / 2, evaluated in
// the reference's order and arithmetic.
QueryResult query_result(const std::vector<int64_t>& rows_good);

struct RetrievalMetrics {
  // The metric that computed these (a `metric` plugin's name; reports carry it as "protocol"),
  // and its junk rule in words ("" where it has none to state).
  std::string protocol = "official";
  std::string junk_rule;
  int64_t queries = 0;        // the denominator: every query, with or without a good item
  int64_t valid_queries = 0;  // queries with at least one good item
  int64_t gallery = 0;        // original gallery length
  int64_t gallery_junk = 0;   // items removed as junk
  int64_t top1_index = 0;     // the CMC index read as R@top1%
  std::vector<double> cmc;    // fractions in [0, 1], length `gallery`
  double ap_sum = 0;          // sum of per-query AP (fractions), in query order
  // Percent, as reported. R@K reads CMC[K-1] (clamped to the last entry for galleries
  // shorter than K).
  double r1 = 0, r5 = 0, r10 = 0, r_top1 = 0, ap = 0;
  double recall_at(int64_t k) const;  // percent; CMC[k-1], clamped
  std::vector<QueryResult> per_query;
};

// The reduction: CMC[k] = (number of queries whose first good is at <= k) / queries; the AP sum
// in query order, divided by queries; both in percent.
RetrievalMetrics reduce_results(std::vector<QueryResult> per_query, const LabelIndex& labels, Protocol protocol);

// Labels of a 1-D (or N x 1) integer tensor as int64 (throws for floating or complex tensors).
std::vector<int64_t> labels_from_tensor(const torch::Tensor& labels, const std::string& what);

}  // namespace dul
