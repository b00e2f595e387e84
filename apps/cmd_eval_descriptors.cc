// dul eval-descriptors --query Q.npy --query-labels QL --gallery G.npy --gallery-labels GL
//   [--metric NAME] [--backend matmul|faiss_flat|faiss_ivf|faiss_hnsw] [--json OUT]
// The benchmarks' metrics (R@1, R@5, R@10, R@top1%, AP) from descriptor files
// (docs/evaluation.md), by a `metric` plugin (official by default). The scoring flags become
// that metric's keys, so a metric that takes none of them names the one given.
// --threads (a global option) sets the CPU threads.
#include <fmt/format.h>
#include <torch/torch.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "apps/cmd_eval_descriptors.h"
#include "apps/plugin_option.h"
#include "core/config/component.h"
#include "core/config/node.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/registry/build_context.h"
#include "core/registry/registry.h"
#include "core/runtime/runtime.h"
#include "retrieval/descriptor_io.h"
#include "retrieval/evaluator.h"
#include "retrieval/metric_family.h"

namespace dul::apps {
namespace {

struct Args {
  std::string query, query_labels, gallery, gallery_labels, json;
  std::string metric = "official";
  std::string device = "cpu";
  // The scoring flags on the command line: the flag, the metric's key it sets, the value.
  struct Key {
    std::string flag, key, value;
  };
  std::vector<Key> keys;
};

// The metric the command line names, its keys from the flags given (checked against its schema
// as a config's are: a wrong one is named).
std::shared_ptr<RetrievalMetric> metric_of(const Args& a) {
  const SourceLoc where{"--metric " + a.metric, 0, 0};
  ConfigNode node = ConfigNode::map(where);
  node.set("type", ConfigNode::scalar(a.metric, false, where), where);
  for (const Args::Key& k : a.keys) {
    const SourceLoc flag{k.flag + (k.value == "false" ? "" : " " + k.value), 0, 0};
    ConfigNode* section = &node;
    std::string key = k.key;
    if (const auto dot = key.find('.'); dot != std::string::npos) {
      section = node.find(key.substr(0, dot));
      if (!section) section = &node.set(key.substr(0, dot), ConfigNode::map(flag), flag);
      key = key.substr(dot + 1);
    }
    section->set(key, ConfigNode::scalar(k.value, false, flag), flag);
  }
  ComponentConfig spec("metric", "official");
  Field<ComponentConfig>::read(node, spec, "metric");
  BuildContext ctx;
  ctx.provide(DescriptorsChecked{});  // load_descriptors checks them, naming the file
  return build_component<MetricFamily>(spec, ctx);
}

int run(const Args& a) {
  const std::shared_ptr<RetrievalMetric> metric = metric_of(a);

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
  EvalReport r = metric->evaluate(q, ql, g, gl);
  r.metrics.protocol = a.metric;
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
  sub.add_option("--metric,--protocol", a->metric,
                 "the metric plugin: official (junk: label -1), sample4geo (also labels without a query), or any "
                 "`dul plugins --family metric` lists")
      ->check(registered_plugin("metric"))
      ->capture_default_str();
  sub.add_option("--json", a->json, "also write the metrics as JSON to this file");
  sub.add_option("--device", a->device, "where scores are computed: cpu, cuda, cuda:N or auto")->capture_default_str();
  // The scoring flags: each one given becomes the metric's key (the defaults are the metric's).
  const EvalOptions d;
  const auto key = [&sub, a](const std::string& flag, const std::string& name, const std::string& help) {
    return sub.add_option_function<std::string>(
        flag,
        [a, flag, name](const std::string& v) {
          a->keys.push_back({flag, name, v});
        },
        help);
  };
  const auto switch_off = [&sub, a](const std::string& flag, const std::string& name, const std::string& help) {
    return sub.add_flag_callback(
        flag,
        [a, flag, name] {
          a->keys.push_back({flag, name, "false"});
        },
        help);
  };
  // An integer flag: CLI11 checks the number (a usage error, exit 2), the metric's schema its range.
  const auto int_key = [&sub, a](const std::string& flag, const std::string& name, const std::string& help) {
    return sub.add_option_function<int64_t>(
        flag,
        [a, flag, name](int64_t v) {
          a->keys.push_back({flag, name, std::to_string(v)});
        },
        help);
  };
  key("--backend", "backend", "matmul (exact; the default), faiss_flat (exact), faiss_ivf or faiss_hnsw (approximate)")
      ->check(CLI::IsMember({"matmul", "faiss_flat", "faiss_ivf", "faiss_hnsw"}));
  switch_off("--no-normalize", "normalize", "score raw inner products (the descriptors are not L2-normalised)");
  int_key("--memory-mib", "memory_mib",
          fmt::format("MiB of scores computed at a time (official's default {})", d.scoring.memory_mib));
  int_key("--chunk-queries", "chunk_queries", "queries per scoring chunk (0: from --memory-mib; official's default)");
  int_key("--k", "k", "FAISS backends: list length per query (0: automatic; official's default)");
  key("--beyond-k", "beyond_k", "FAISS backends, positives beyond k: rescore (exact; the default) or truncate")
      ->check(CLI::IsMember({"rescore", "truncate"}));
  int_key("--nlist", "faiss.nlist", "faiss_ivf: cells (0: automatic; official's default)");
  int_key("--nprobe", "faiss.nprobe",
          fmt::format("faiss_ivf: cells visited per query (official's default {})", d.faiss.nprobe));
  int_key("--hnsw-m", "faiss.hnsw_m",
          fmt::format("faiss_hnsw: links per node (official's default {})", d.faiss.hnsw_m));
  int_key("--ef-search", "faiss.ef_search",
          fmt::format("faiss_hnsw: search beam width (official's default {})", d.faiss.ef_search));
  int_key("--ef-construction", "faiss.ef_construction",
          fmt::format("faiss_hnsw: build beam width (official's default {})", d.faiss.ef_construction));
  switch_off("--no-index-recall", "index_recall", "approximate backends: skip the recall@k against exact search");
  return [a] { return run(*a); };
}

const CommandSetup kEvalDescriptorsSetup("eval-descriptors", setup_eval_descriptors, Reach::TorchOnly);

}  // namespace dul::apps
