#include "retrieval/metrics.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>

#include "core/error.h"

namespace dul {

const char* protocol_name(Protocol p) { return p == Protocol::official ? "official" : "sample4geo"; }

Protocol parse_protocol(const std::string& name) {
  for (const auto& [n, v] : enum_table(Protocol{}))
    if (name == n) return v;
  throw Error("unknown protocol '" + name + "'; choices: official, sample4geo");
}

int64_t top1_percent_index(int64_t gallery_size) {
  // Python: round(len(gallery) * 0.01); the product in double, rounded half to even (rint in
  // the default rounding mode).
  return static_cast<int64_t>(std::rint(static_cast<double>(gallery_size) * 0.01));
}

const std::vector<int64_t>& LabelIndex::goods(int64_t query_label) const {
  static const std::vector<int64_t> none;
  if (query_label == -1) return none;  // -1 items are junk, never good
  auto it = by_label.find(query_label);
  return it == by_label.end() ? none : it->second;
}

int64_t LabelIndex::max_goods(const std::vector<int64_t>& query_labels) const {
  size_t m = 0;
  for (int64_t l : query_labels) m = std::max(m, goods(l).size());
  return static_cast<int64_t>(m);
}

LabelIndex build_label_index(const std::vector<int64_t>& query_labels, const std::vector<int64_t>& gallery_labels,
                             Protocol protocol) {
  LabelIndex li;
  li.gallery_size = static_cast<int64_t>(gallery_labels.size());
  li.labels = gallery_labels;
  li.is_junk.assign(gallery_labels.size(), 0);
  std::unordered_set<int64_t> query_set;
  if (protocol == Protocol::sample4geo) query_set.insert(query_labels.begin(), query_labels.end());
  for (size_t i = 0; i < gallery_labels.size(); ++i) {
    const int64_t l = gallery_labels[i];
    const bool junk = l == -1 || (protocol == Protocol::sample4geo && query_set.count(l) == 0);
    li.is_junk[i] = junk;
    if (junk) continue;
    li.by_label[l].push_back(static_cast<int64_t>(i));
    li.kept.push_back(static_cast<int64_t>(i));
    li.kept_labels.push_back(l);
  }
  return li;
}

QueryResult query_result(const std::vector<int64_t>& rows_good) {
  QueryResult r;
  if (rows_good.empty()) return r;
  r.first = rows_good[0];
  const size_t ngood = rows_good.size();
  double ap = 0;
  for (size_t i = 0; i < ngood; ++i) {
    const double d_recall = 1.0 / static_cast<double>(ngood);
    const double precision = static_cast<double>(i + 1) * 1.0 / static_cast<double>(rows_good[i] + 1);
    const double old_precision =
        rows_good[i] != 0 ? static_cast<double>(i) * 1.0 / static_cast<double>(rows_good[i]) : 1.0;
    ap = ap + d_recall * (old_precision + precision) / 2;
  }
  r.ap = ap;
  return r;
}

double RetrievalMetrics::recall_at(int64_t k) const {
  if (cmc.empty() || k < 1) return 0;
  return 100.0 * cmc[static_cast<size_t>(std::min<int64_t>(k - 1, static_cast<int64_t>(cmc.size()) - 1))];
}

RetrievalMetrics reduce_results(std::vector<QueryResult> per_query, const LabelIndex& labels, Protocol protocol) {
  RetrievalMetrics m;
  m.protocol = protocol_name(protocol);
  m.junk_rule = protocol == Protocol::official ? "junk: label -1" : "junk: label -1 and labels without a query";
  m.queries = static_cast<int64_t>(per_query.size());
  m.gallery = labels.gallery_size;
  m.gallery_junk = labels.junk();
  m.top1_index = top1_percent_index(m.gallery);
  std::vector<int64_t> hits(static_cast<size_t>(m.gallery) + 1, 0);
  for (const QueryResult& q : per_query) {
    if (q.first < 0) continue;  // no good item: skipped, but in the denominator
    ++m.valid_queries;
    ++hits[static_cast<size_t>(std::min(q.first, m.gallery))];
    m.ap_sum += q.ap;  // query order, as the reference's loop
  }
  m.cmc.assign(static_cast<size_t>(m.gallery), 0.0);
  int64_t cum = 0;
  for (int64_t k = 0; k < m.gallery; ++k) {
    cum += hits[static_cast<size_t>(k)];
    m.cmc[static_cast<size_t>(k)] = m.queries ? static_cast<double>(cum) / static_cast<double>(m.queries) : 0.0;
  }
  m.r1 = m.recall_at(1);
  m.r5 = m.recall_at(5);
  m.r10 = m.recall_at(10);
  m.r_top1 = m.recall_at(m.top1_index + 1);
  m.ap = m.queries ? m.ap_sum / static_cast<double>(m.queries) * 100 : 0.0;
  m.per_query = std::move(per_query);
  return m;
}

std::vector<int64_t> labels_from_tensor(const torch::Tensor& labels, const std::string& what) {
  if (!labels.defined()) throw Error(what + ": undefined tensor");
  if (labels.is_floating_point() || labels.is_complex())
    throw Error(what + ": labels must be integers, got a " + std::string(c10::toString(labels.scalar_type())) +
                " tensor");
  torch::Tensor t = labels;
  if (t.dim() == 2 && t.size(1) == 1) t = t.squeeze(1);
  if (t.dim() != 1) throw Error(what + ": labels must be a 1-D tensor, got " + std::to_string(t.dim()) + " dimensions");
  t = t.to(torch::kCPU, torch::kLong).contiguous();
  const int64_t* p = t.data_ptr<int64_t>();
  return std::vector<int64_t>(p, p + t.numel());
}

}  // namespace dul
