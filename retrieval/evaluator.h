// Whole evaluations: descriptors and labels in, the protocol's metrics out, through one of the
// backends (docs/evaluation.md):
//
//   matmul       exact: blocked matrix multiply and rank counting (retrieval/scoring.h)
//   faiss_flat   exact: FAISS IndexFlatIP top-k lists
//   faiss_ivf    approximate: IndexIVFFlat (nlist, nprobe)
//   faiss_hnsw   approximate: IndexHNSWFlat (M, efSearch)
//
// The FAISS backends compute the metrics from top-k lists (retrieval/topk_metrics.h); queries
// whose list misses one of their good items are re-scored exactly (beyond_k: rescore) or
// approximated (beyond_k: truncate). Approximate indexes also report their recall@k against
// exact search.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <torch/types.h>
#include <nlohmann/json_fwd.hpp>

#include "core/config/fields.h"
#include "retrieval/eval_options.h"
#include "retrieval/faiss_backend.h"
#include "retrieval/metrics.h"
#include "retrieval/scoring.h"

namespace dul {

const char* backend_name(Backend b);
Backend parse_backend(const std::string& name);  // throws Error naming the choices

struct EvalReport {
  RetrievalMetrics metrics;
  Backend backend = Backend::matmul;
  bool own_scoring = false;  // a metric plugin that scores by its own means: `backend` does not apply
  int64_t dim = 0;
  int threads = 0;
  int64_t k = 0;                   // FAISS backends
  int64_t incomplete_queries = 0;  // FAISS: queries with positives beyond their list
  int64_t rescored_queries = 0;
  double index_recall = -1;  // approximate FAISS backends, in [0, 1]; -1: not measured
  std::string device;
  std::vector<std::pair<std::string, double>> timings_s;  // step -> seconds, "total" last
};

// Checks shapes, label counts and finiteness (messages say "query descriptors", "gallery labels").
void check_eval_inputs(const torch::Tensor& query, size_t query_labels, const torch::Tensor& gallery,
                       size_t gallery_labels, bool check_finite = true);

EvalReport evaluate(const torch::Tensor& query, const std::vector<int64_t>& query_labels, const torch::Tensor& gallery,
                    const std::vector<int64_t>& gallery_labels, Protocol protocol, const EvalOptions& o = {});

// Automatic k of the FAISS backends.
int64_t auto_topk(const LabelIndex& labels, const std::vector<int64_t>& query_labels);

// Top-level keys R@1, R@5, R@10, R@top1, AP (percent), protocol, counts, the R@top1 index,
// backend details and timings.
nlohmann::json report_json(const EvalReport& r);
std::string report_table(const EvalReport& r);

}  // namespace dul
