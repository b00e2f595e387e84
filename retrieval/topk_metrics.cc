#include "retrieval/topk_metrics.h"

#include <algorithm>
#include <iterator>

#include "core/error.h"

namespace dul {

std::vector<QueryResult> results_from_topk(const TopK& t, const std::vector<int64_t>& query_labels,
                                           const LabelIndex& labels, std::vector<int64_t>* incomplete) {
  if (static_cast<int64_t>(query_labels.size()) != t.queries)
    throw Error("top-k lists for " + std::to_string(t.queries) + " queries but " + std::to_string(query_labels.size()) +
                " query labels");
  std::vector<QueryResult> out(static_cast<size_t>(t.queries));
  std::vector<int64_t> rows;
  for (int64_t q = 0; q < t.queries; ++q) {
    const int64_t ql = query_labels[static_cast<size_t>(q)];
    const size_t ngood = labels.goods(ql).size();
    if (ngood == 0) continue;  // first = -1: skipped
    rows.clear();
    int64_t len = 0;
    const size_t off = static_cast<size_t>(q * t.k);
    for (int64_t i = 0; i < t.k; ++i) {
      const int64_t id = t.ids[off + static_cast<size_t>(i)];
      if (id < 0) break;  // rows are sorted; -1 only at the end
      if (labels.kept_labels[static_cast<size_t>(id)] == ql) rows.push_back(i);
      len = i + 1;
    }
    if (rows.size() < ngood) {
      if (incomplete) incomplete->push_back(q);
      for (int64_t p = len; rows.size() < ngood; ++p) rows.push_back(p);
    }
    out[static_cast<size_t>(q)] = query_result(rows);
  }
  return out;
}

double topk_recall(const TopK& approx, const TopK& exact) {
  if (approx.queries != exact.queries || approx.k != exact.k) throw Error("topk_recall: lists of different shapes");
  if (approx.queries == 0) return 1.0;
  double sum = 0;
  std::vector<int64_t> a, e;
  for (int64_t q = 0; q < approx.queries; ++q) {
    const size_t off = static_cast<size_t>(q * approx.k);
    a.clear();
    e.clear();
    for (int64_t i = 0; i < approx.k; ++i) {
      if (approx.ids[off + static_cast<size_t>(i)] >= 0) a.push_back(approx.ids[off + static_cast<size_t>(i)]);
      if (exact.ids[off + static_cast<size_t>(i)] >= 0) e.push_back(exact.ids[off + static_cast<size_t>(i)]);
    }
    if (e.empty()) {
      sum += 1;
      continue;
    }
    std::sort(a.begin(), a.end());
    std::sort(e.begin(), e.end());
    std::vector<int64_t> common;
    std::set_intersection(a.begin(), a.end(), e.begin(), e.end(), std::back_inserter(common));
    sum += static_cast<double>(common.size()) / static_cast<double>(e.size());
  }
  return sum / static_cast<double>(approx.queries);
}

}  // namespace dul
