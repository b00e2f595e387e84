#include "retrieval/faiss_backend.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include <torch/torch.h>

#include "core/error.h"
#include "core/runtime/stopwatch.h"

#ifdef DUL_HAVE_FAISS
#include <faiss/IndexFlat.h>
#include <faiss/IndexHNSW.h>
#include <faiss/IndexIVFFlat.h>
#include <faiss/impl/FaissException.h>
#endif

namespace dul {

const char* faiss_index_name(FaissIndexKind k) {
  switch (k) {
    case FaissIndexKind::flat:
      return "IndexFlatIP";
    case FaissIndexKind::ivf:
      return "IndexIVFFlat";
    case FaissIndexKind::hnsw:
      return "IndexHNSWFlat";
  }
  return "?";
}

int64_t auto_nlist(int64_t n) {
  const int64_t by_sqrt = static_cast<int64_t>(std::lround(4.0 * std::sqrt(static_cast<double>(n))));
  return std::max<int64_t>(1, std::min(by_sqrt, n / 39));
}

#ifdef DUL_HAVE_FAISS

bool faiss_available() { return true; }

TopK faiss_search(FaissIndexKind kind, const torch::Tensor& query, const torch::Tensor& gallery, int64_t k,
                  const FaissOptions& fo, const ScoringOptions& o, FaissTimings* timings) {
  torch::NoGradGuard no_grad;
  const torch::Tensor g = gallery.to(torch::kCPU, torch::kFloat).contiguous();
  const int64_t n = g.size(0), d = g.size(1), nq = query.size(0);
  if (k < 1) throw Error("faiss search: k must be >= 1, got " + std::to_string(k));
  TopK t;
  t.queries = nq;
  t.k = k;
  t.scores.assign(static_cast<size_t>(nq * k), 0.0f);
  t.ids.assign(static_cast<size_t>(nq * k), -1);
  if (n == 0) return t;
  try {
    auto t0 = std::chrono::steady_clock::now();
    std::unique_ptr<faiss::IndexFlatIP> quantizer;
    std::unique_ptr<faiss::Index> index;
    const float* gx = g.data_ptr<float>();
    switch (kind) {
      case FaissIndexKind::flat:
        index = std::make_unique<faiss::IndexFlatIP>(d);
        break;
      case FaissIndexKind::ivf: {
        const int64_t nlist = std::min(n, fo.nlist > 0 ? fo.nlist : auto_nlist(n));
        quantizer = std::make_unique<faiss::IndexFlatIP>(d);
        auto ivf = std::make_unique<faiss::IndexIVFFlat>(quantizer.get(), d, static_cast<size_t>(nlist),
                                                         faiss::METRIC_INNER_PRODUCT);
        ivf->cp.verbose = false;
        ivf->train(n, gx);
        ivf->nprobe = static_cast<size_t>(std::min(fo.nprobe, nlist));
        index = std::move(ivf);
        break;
      }
      case FaissIndexKind::hnsw: {
        auto h = std::make_unique<faiss::IndexHNSWFlat>(static_cast<int>(d), static_cast<int>(fo.hnsw_m),
                                                        faiss::METRIC_INNER_PRODUCT);
        h->hnsw.efConstruction = static_cast<int>(fo.ef_construction);
        h->hnsw.efSearch = static_cast<int>(std::max(fo.ef_search, k));
        index = std::move(h);
        break;
      }
    }
    index->add(n, gx);
    if (timings) timings->build_s = seconds_since(t0);

    t0 = std::chrono::steady_clock::now();
    const int64_t rows = query_chunk_rows(nq, d + 3 * k, o);  // a normalised query, k scores, k ids
    std::vector<int64_t> ids;  // faiss's idx_t: Index::idx_t in 1.7, faiss::idx_t from 1.7.4
    for (int64_t q0 = 0; q0 < nq; q0 += rows) {
      const int64_t q1 = std::min(nq, q0 + rows);
      torch::Tensor qc = query.slice(0, q0, q1).to(torch::kCPU);
      qc = (o.normalize ? l2_normalize(qc) : qc.to(torch::kFloat)).contiguous();
      ids.resize(static_cast<size_t>((q1 - q0) * k));
      index->search(q1 - q0, qc.data_ptr<float>(), k, t.scores.data() + q0 * k, ids.data());
      std::copy(ids.begin(), ids.end(), t.ids.begin() + q0 * k);
    }
    if (timings) timings->search_s = seconds_since(t0);
  } catch (const faiss::FaissException& e) {
    throw Error(std::string("faiss (") + faiss_index_name(kind) + "): " + e.what());
  }
  // Missing results come back as id -1 (fewer than k reachable items).
  sort_topk_rows(t);
  return t;
}

#else

bool faiss_available() { return false; }

TopK faiss_search(FaissIndexKind kind, const torch::Tensor&, const torch::Tensor&, int64_t, const FaissOptions&,
                  const ScoringOptions&, FaissTimings*) {
  throw Error(std::string("the ") + faiss_index_name(kind) +
              " backend is unavailable: dul was not built with FAISS (install libfaiss-dev and reconfigure)");
}

#endif

}  // namespace dul
