// The retrieval options (scoring, descriptors, dataset evaluation) and the metric plugins' schemas:
// torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/component.h"
#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

enum class Protocol { official, sample4geo };
inline const EnumTable<Protocol>& enum_table(Protocol) {
  static const EnumTable<Protocol> t = {{"official", Protocol::official}, {"sample4geo", Protocol::sample4geo}};
  return t;
}

enum class Backend { matmul, faiss_flat, faiss_ivf, faiss_hnsw };
inline const EnumTable<Backend>& enum_table(Backend) {
  static const EnumTable<Backend> t = {{"matmul", Backend::matmul},
                                       {"faiss_flat", Backend::faiss_flat},
                                       {"faiss_ivf", Backend::faiss_ivf},
                                       {"faiss_hnsw", Backend::faiss_hnsw}};
  return t;
}

enum class BeyondK { rescore, truncate };
inline const EnumTable<BeyondK>& enum_table(BeyondK) {
  static const EnumTable<BeyondK> t = {{"rescore", BeyondK::rescore}, {"truncate", BeyondK::truncate}};
  return t;
}

struct FaissOptions {
  int64_t nlist = 0;              // IVF cells; 0: min(4 sqrt(n), n / 39), at least 1
  int64_t nprobe = 16;            // IVF cells visited per query
  int64_t hnsw_m = 32;            // HNSW links per node
  int64_t ef_construction = 200;  // HNSW build-time beam
  int64_t ef_search = 128;        // HNSW search beam (raised to k when smaller)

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

struct ScoringOptions {
  bool normalize = true;      // L2-normalise both sides (the reference does)
  int64_t memory_mib = 256;   // budget of the score buffer (one chunk of the score matrix)
  int64_t chunk_queries = 0;  // queries per chunk; 0: from memory_mib
  int threads = 0;            // ranking threads; 0: LibTorch's intra-op thread count

  template <class V>
  void visit(V& v) {
    v("normalize", normalize, "score cosines (inner products of L2-normalised descriptors); false: raw inner products");
    v("memory_mib", memory_mib, "MiB of scores computed at a time (one chunk of queries x gallery)");
    v("chunk_queries", chunk_queries, "queries per scoring chunk; 0 derives it from memory_mib");
    v("threads", threads, "threads ranking the queries; 0 uses LibTorch's intra-op thread count");
  }
  void validate() const {
    require(memory_mib > 0, "memory_mib", "must be > 0, got {}", memory_mib);
    require(chunk_queries >= 0, "chunk_queries", "must be >= 0, got {}", chunk_queries);
    require(threads >= 0, "threads", "must be >= 0, got {}", threads);
  }
};

struct EvalOptions {
  Backend backend = Backend::matmul;
  ScoringOptions scoring;  // its keys sit at this level
  int64_t k = 0;           // FAISS lists' length; 0: automatic
  BeyondK beyond_k = BeyondK::rescore;
  bool index_recall = true;  // approximate indexes: recall@k against exact search
  FaissOptions faiss;
  // Not a config key: false when the caller has checked the descriptors for NaN and infinities
  // already (dul eval-descriptors does while loading, naming the file), saving a pass over them.
  bool check_finite = true;

  template <class V>
  void visit(V& v) {
    v("backend", backend, "matmul (exact), faiss_flat (exact), faiss_ivf or faiss_hnsw (approximate)");
    scoring.visit(v);
    v("k", k,
      "FAISS backends: list length per query; 0 picks min(gallery, max(100, top1 index + 1, 2 x most positives))");
    v("beyond_k", beyond_k,
      "FAISS backends, queries with positives beyond k: rescore (exact) or truncate (approximate)");
    v("index_recall", index_recall, "faiss_ivf/faiss_hnsw: also measure recall@k against exact search");
    v("faiss", faiss, "FAISS index parameters");
  }
  void validate() const {
    scoring.validate();
    faiss.validate();
    require(k >= 0, "k", "must be >= 0, got {}", k);
  }
};

enum class Readout { Flatten, AvgPool, Gem };
inline const EnumTable<Readout>& enum_table(Readout) {
  static const EnumTable<Readout> t = {
      {"flatten", Readout::Flatten}, {"avgpool", Readout::AvgPool}, {"gem", Readout::Gem}};
  return t;
}

struct DescriptorOptions {
  Readout readout = Readout::Flatten;
  int64_t pool_size = 4;  // avgpool / gem: output grid side
  double gem_p = 3.0;
  bool flip_tta = false;
  int64_t t_star = -1;  // -1: the noise schedule's t_star
  int64_t batch_size = 16;
  int workers = 2;  // image loading threads
  // > 1: each satellite is described at this many turns and a query meets it at the best one
  // (retrieval/turns.h): for prompts in a reconstruction's own frame, whose turn against the
  // north-up satellite is unknown. 1: the satellite as it is (the paper's).
  int satellite_turns = 1;
  template <class V>
  void visit(V& v) {
    v("readout", readout, "flatten (the paper's), avgpool or gem to a pool_size grid");
    v("satellite_turns", satellite_turns,
      "describe each satellite at this many turns; a query scores the best (1: as it is, the paper's)");
    v("pool_size", pool_size, "avgpool / gem: side of the pooled grid");
    v("gem_p", gem_p, "gem: the power p");
    v("flip_tta", flip_tta,
      "add the descriptor of the horizontally flipped image, then normalise (as the benchmarks' code)");
    v("t_star", t_star, "the query descriptors' noise step; -1 takes model.noise.t_star");
    v("batch_size", batch_size, "images per forward pass");
    v("workers", workers, "image loading threads");
  }
  void validate() const {
    require(pool_size >= 1, "pool_size", "must be >= 1");
    require(gem_p > 0, "gem_p", "must be > 0");
    require(batch_size >= 1, "batch_size", "must be >= 1");
    require(t_star >= -1, "t_star", "must be >= 0, or -1 for model.noise.t_star; got {}", t_star);
    require(workers >= 0, "workers", "must be >= 0, got {}", workers);
    require(satellite_turns >= 1 && satellite_turns <= 360, "satellite_turns", "must lie in [1, 360], got {}",
            satellite_turns);
  }
};

struct DatasetEvalOptions {
  DescriptorOptions descriptors;
  // The `metric` plugin that scores the descriptors, with its own keys: the two protocols take
  // the evaluation settings (backend, memory_mib, FAISS parameters; EvalOptions).
  ComponentConfig metric{"metric", "official"};
  int64_t max_queries = 0;  // > 0: an evenly spaced subset of the drone queries (quick validation)
  template <class V>
  void visit(V& v) {
    v("descriptors", descriptors, "descriptor extraction");
    v("metric", metric,
      "the metric plugin and its keys: official (the benchmarks' code), sample4geo (gallery places without queries "
      "are junk), or another registered one");
    v("max_queries", max_queries, "evaluate an evenly spaced subset of this many drone queries (0: all)");
  }
  void validate() const { require(max_queries >= 0, "max_queries", "must be >= 0 (0: all), got {}", max_queries); }
};

inline const PluginSchema<EvalOptions> kOfficialSchema(
    "metric", "official", "University-1652 / SUES-200 official CMC and AP (junk: label -1)");
inline const PluginSchema<EvalOptions> kSample4GeoSchema(
    "metric", "sample4geo", "Sample4Geo's CMC and AP (also junk: gallery labels without a query)");

}  // namespace dul
