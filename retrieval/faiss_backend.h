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
#include "retrieval/scoring.h"

namespace dul {

enum class FaissIndexKind { flat, ivf, hnsw };
const char* faiss_index_name(FaissIndexKind k);

struct FaissOptions {
  int64_t nlist = 0;             // IVF cells; 0: min(4 sqrt(n), n / 39), at least 1
  int64_t nprobe = 16;           // IVF cells visited per query
  int64_t hnsw_m = 32;           // HNSW links per node
  int64_t ef_construction = 200; // HNSW build-time beam
  int64_t ef_search = 128;       // HNSW search beam (raised to k when smaller)

  template <class V>
  void visit(V& v) {
    v("nlist", nlist, "faiss_ivf: inverted-list cells; 0 picks min(4 sqrt(n), n/39)");
    v("nprobe", nprobe, "faiss_ivf: cells visited per query");
    v("hnsw_m", hnsw_m, "faiss_hnsw: links per node (M)");
    v("ef_construction", ef_construction, "faiss_hnsw: beam width while building");
    v("ef_search", ef_search, "faiss_hnsw: beam width while searching (at least k)");
  }
  void validate() const {
    require(nlist >= 0, "nlist", "must be >= 0, got {}", nlist);
    require(nprobe >= 1, "nprobe", "must be >= 1, got {}", nprobe);
    require(hnsw_m >= 2, "hnsw_m", "must be >= 2, got {}", hnsw_m);
    require(ef_construction >= 1, "ef_construction", "must be >= 1, got {}", ef_construction);
    require(ef_search >= 1, "ef_search", "must be >= 1, got {}", ef_search);
  }
};

// Whether this build links FAISS.
bool faiss_available();

int64_t auto_nlist(int64_t gallery_rows);

struct FaissTimings {
  double build_s = 0;   // train + add
  double search_s = 0;
};

// Indexes `gallery` (junk_free_gallery: float32, junk removed, normalised) and returns each
// query's top-k (ids are rows of `gallery`). Queries are normalised per chunk (o.normalize)
// and searched chunk by chunk. Throws Error without FAISS or when FAISS refuses the parameters.
TopK faiss_search(FaissIndexKind kind, const torch::Tensor& query, const torch::Tensor& gallery, int64_t k,
                  const FaissOptions& fo, const ScoringOptions& o, FaissTimings* timings = nullptr);

}  // namespace dul
