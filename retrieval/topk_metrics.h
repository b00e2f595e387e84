// Metrics from top-k lists (the FAISS backends). The lists rank the junk-free gallery (junk
// already removed), so a position in a list is the position after junk removal.
//
// A query whose list holds all of its good items gets exact values for that list's ranking.
// A query with good items missing from its list is `incomplete`: its found goods keep their
// positions and the missing ones are placed right after the list (positions L, L+1, ... where
// L is the list's length). CMC[i] is then exact for i < L, and both CMC beyond L and AP are
// optimistic approximations. The evaluator can instead re-score the incomplete queries exactly
// (beyond_k: rescore, the default).
#pragma once

#include <cstdint>
#include <vector>

#include "retrieval/metrics.h"
#include "retrieval/scoring.h"

namespace dul {

// Per-query results; `incomplete` receives the queries (in order) with goods missing.
std::vector<QueryResult> results_from_topk(const TopK& t, const std::vector<int64_t>& query_labels,
                                           const LabelIndex& labels, std::vector<int64_t>* incomplete);

// Mean over queries of |approx_q ∩ exact_q| / |exact_q| (the index's recall@k against exact search).
double topk_recall(const TopK& approx, const TopK& exact);

}  // namespace dul
