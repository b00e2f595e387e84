// Retrieval where an item has several descriptors (its image at several turns: retrieval/turns.h):
// an item's score against another is the best cosine over their variants' pairs, so that a prompt
// in a reconstruction's own frame meets its satellite at whichever turn they agree. The ranking,
// ties and metrics are the evaluator's (retrieval/scoring.h, metrics.h): only the score differs.
#pragma once

#include <vector>

#include <torch/types.h>

#include "retrieval/evaluator.h"

namespace dul {

// query: [Nq x query_variants, D], gallery: [Ng x gallery_variants, D], item-major, L2-normalised
// rows (cosines). Exact, matmul in query chunks.
EvalReport evaluate_pooled(const torch::Tensor& query, int64_t query_variants, const std::vector<int64_t>& query_labels,
                           const torch::Tensor& gallery, int64_t gallery_variants,
                           const std::vector<int64_t>& gallery_labels, Protocol protocol, const ScoringOptions& o = {});

// The [Nq, Ng] pooled scores of one chunk of queries (for the report and the tests).
torch::Tensor pooled_scores(const torch::Tensor& query, int64_t query_variants, const torch::Tensor& gallery,
                            int64_t gallery_variants);

}  // namespace dul
