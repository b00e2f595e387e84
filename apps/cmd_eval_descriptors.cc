// dul eval-descriptors --query Q.npy --query-labels QL --gallery G.npy --gallery-labels GL
//   [--protocol official|sample4geo] [--backend matmul|faiss_flat|faiss_ivf|faiss_hnsw] [--json OUT]
// The benchmarks' metrics (R@1, R@5, R@10, R@top1%, AP) from descriptor files
// (docs/evaluation.md). --threads (a global option) sets the CPU threads.
#include <fmt/format.h>
#include <torch/torch.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "apps/cmd_eval_descriptors.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/runtime/runtime.h"
#include "retrieval/descriptor_io.h"
#include "retrieval/evaluator.h"

namespace dul::apps {
namespace {

struct Args {
  std::string query, query_labels, gallery, gallery_labels, json;
  std::string protocol = "official";
  std::string backend = "matmul";
  std::string beyond_k = "rescore";
  std::string device = "cpu";
  bool no_normalize = false;
  bool no_index_recall = false;
  EvalOptions o;
};

int run(const Args& a) {
  EvalOptions o = a.o;
  o.backend = parse_backend(a.backend);
  o.beyond_k = a.beyond_k == "truncate" ? BeyondK::truncate : BeyondK::rescore;
  o.scoring.normalize = !a.no_normalize;
  o.index_recall = !a.no_index_recall;
  try {
    o.validate();
  } catch (const OptionError& e) {
    throw Error(std::string("eval-descriptors: ") + e.what());
  }
  const Protocol protocol = parse_protocol(a.protocol);

  torch::Tensor q = load_descriptors(a.query);
  torch::Tensor g = load_descriptors(a.gallery);
  const std::vector<int64_t> ql = load_labels(a.query_labels);
  const std::vector<int64_t> gl = load_labels(a.gallery_labels);
  if (q.size(1) != g.size(1))
    throw Error(fmt::format("{} holds {}-dimensional descriptors but {} holds {}-dimensional ones", a.query, q.size(1),
                            a.gallery, g.size(1)));
  if (static_cast<int64_t>(ql.size()) != q.size(0))
    throw Error(
        fmt::format("{}: {} labels for the {} descriptors of {}", a.query_labels, ql.size(), q.size(0), a.query));
  if (static_cast<int64_t>(gl.size()) != g.size(0))
    throw Error(
        fmt::format("{}: {} labels for the {} descriptors of {}", a.gallery_labels, gl.size(), g.size(0), a.gallery));

  const c10::Device device = resolve_device(a.device);
  if (!device.is_cpu()) {
    q = q.to(device);
    g = g.to(device);
  }
  o.check_finite = false;  // load_descriptors checked, naming the file
  const EvalReport r = evaluate(q, ql, g, gl, protocol, o);
  fmt::print("{}", report_table(r));
  if (!a.json.empty()) {
    nlohmann::json j = report_json(r);
    j["files"] = {{"query", a.query},
                  {"query_labels", a.query_labels},
                  {"gallery", a.gallery},
                  {"gallery_labels", a.gallery_labels}};
    write_file_atomic(a.json, j.dump(2) + "\n");
    fmt::print("wrote {}\n", a.json);
  }
  return 0;
}

}  // namespace

Runner setup_eval_descriptors(CLI::App& sub) {
  auto a = std::make_shared<Args>();
  sub.footer(
      "CPU threads: the global --threads N (0: every core). Protocols, backends and file formats: docs/evaluation.md");
  sub.add_option("--query", a->query, "query descriptors: .npy, float32 (or float64) [N, D]")->required();
  sub.add_option("--query-labels", a->query_labels, "query labels: integer .npy [N], or text with one integer per line")
      ->required();
  sub.add_option("--gallery", a->gallery, "gallery descriptors: .npy, float32 (or float64) [M, D]")->required();
  sub.add_option("--gallery-labels", a->gallery_labels, "gallery labels (-1: junk), as --query-labels")->required();
  sub.add_option("--protocol", a->protocol, "official (junk: label -1) or sample4geo (also labels without a query)")
      ->check(CLI::IsMember({"official", "sample4geo"}))
      ->capture_default_str();
  sub.add_option("--backend", a->backend, "matmul (exact), faiss_flat (exact), faiss_ivf or faiss_hnsw (approximate)")
      ->check(CLI::IsMember({"matmul", "faiss_flat", "faiss_ivf", "faiss_hnsw"}))
      ->capture_default_str();
  sub.add_option("--json", a->json, "also write the metrics as JSON to this file");
  sub.add_option("--device", a->device, "where scores are computed: cpu, cuda, cuda:N or auto")->capture_default_str();
  sub.add_flag("--no-normalize", a->no_normalize, "score raw inner products (the descriptors are not L2-normalised)");
  sub.add_option("--memory-mib", a->o.scoring.memory_mib, "MiB of scores computed at a time")->capture_default_str();
  sub.add_option("--chunk-queries", a->o.scoring.chunk_queries, "queries per scoring chunk (0: from --memory-mib)")
      ->capture_default_str();
  sub.add_option("--k", a->o.k, "FAISS backends: list length per query (0: automatic)")->capture_default_str();
  sub.add_option("--beyond-k", a->beyond_k,
                 "FAISS backends, positives beyond k: rescore (exact) or truncate (approximate)")
      ->check(CLI::IsMember({"rescore", "truncate"}))
      ->capture_default_str();
  sub.add_option("--nlist", a->o.faiss.nlist, "faiss_ivf: cells (0: automatic)")->capture_default_str();
  sub.add_option("--nprobe", a->o.faiss.nprobe, "faiss_ivf: cells visited per query")->capture_default_str();
  sub.add_option("--hnsw-m", a->o.faiss.hnsw_m, "faiss_hnsw: links per node")->capture_default_str();
  sub.add_option("--ef-search", a->o.faiss.ef_search, "faiss_hnsw: search beam width")->capture_default_str();
  sub.add_option("--ef-construction", a->o.faiss.ef_construction, "faiss_hnsw: build beam width")
      ->capture_default_str();
  sub.add_flag("--no-index-recall", a->no_index_recall, "approximate backends: skip the recall@k against exact search");
  return [a] { return run(*a); };
}

const CommandSetup kEvalDescriptorsSetup("eval-descriptors", setup_eval_descriptors, Reach::TorchOnly);

}  // namespace dul::apps
