// FAISS search backends (Debian's libfaiss-dev; optional at build time): exact inner product
// (IndexFlatIP) and two approximate indexes, IVF (IndexIVFFlat: nlist cells, nprobe visited)
// and HNSW (IndexHNSWFlat: M links, efSearch). Scores are inner products of the prepared
// (normalised) descriptors, i.e. cosines, as in the matmul path. A build without FAISS still
// has these functions: faiss_available() is false and faiss_search throws
// "not built with FAISS".
#pragma once

#include <cstdint>
#include <string>

#include <torch/types.h>

#include "core/config/fields.h"
#include "retrieval/eval_options.h"
#include "retrieval/scoring.h"

namespace dul {

enum class FaissIndexKind { flat, ivf, hnsw };
const char* faiss_index_name(FaissIndexKind k);

// Whether this build links FAISS.
bool faiss_available();

int64_t auto_nlist(int64_t gallery_rows);

struct FaissTimings {
  double build_s = 0;  // train + add
  double search_s = 0;
};

// Indexes `gallery` (junk_free_gallery: float32, junk removed, normalised) and returns each
// query's top-k (ids are rows of `gallery`). Queries are normalised per chunk (o.normalize)
// and searched chunk by chunk. Throws Error without FAISS or when FAISS refuses the parameters.
TopK faiss_search(FaissIndexKind kind, const torch::Tensor& query, const torch::Tensor& gallery, int64_t k,
                  const FaissOptions& fo, const ScoringOptions& o, FaissTimings* timings = nullptr);

}  // namespace dul
