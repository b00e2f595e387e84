// The `metric` family's built-in plugins: one per protocol, its keys the evaluation settings
// (EvalOptions), and the defaults every metric inherits.
//
//   eval: {metric: {type: official, backend: matmul, memory_mib: 512}}
#include <string>

#include <fmt/format.h>

#include "core/error.h"
#include "core/registry/build_context.h"
#include "core/registry/registry.h"
#include "core/runtime/stopwatch.h"
#include "retrieval/eval_options.h"
#include "retrieval/evaluator.h"
#include "retrieval/metric_family.h"
#include "retrieval/pooled_scoring.h"

namespace dul {

EvalReport RetrievalMetric::evaluate(const torch::Tensor& query, const std::vector<int64_t>& query_labels,
                                     const torch::Tensor& gallery, const std::vector<int64_t>& gallery_labels) const {
  const auto t0 = SteadyClock::now();
  check_eval_inputs(query, query_labels.size(), gallery, gallery_labels.size());
  EvalReport r;
  r.own_scoring = true;
  r.dim = query.size(1);
  r.device = gallery.device().str();
  r.metrics = compute(query, query_labels, gallery, gallery_labels);
  r.timings_s.emplace_back("total", seconds_since(t0));
  return r;
}

EvalReport RetrievalMetric::evaluate_pooled(const torch::Tensor&, int64_t, const std::vector<int64_t>&,
                                            const torch::Tensor&, int64_t, const std::vector<int64_t>&) const {
  throw Error(
      "this metric scores one descriptor per item; items described at several turns "
      "(eval.descriptors.satellite_turns > 1) need a metric that pools them (official, sample4geo)");
}

std::shared_ptr<RetrievalMetric> build_metric(const DatasetEvalOptions& o) {
  BuildContext ctx;
  std::shared_ptr<RetrievalMetric> m = build_component<MetricFamily>(o.metric, ctx);
  if (o.descriptors.satellite_turns > 1 && !m->pools_variants())
    throw ConfigError(fmt::format(
        "eval.metric '{}' scores one descriptor per item, but eval.descriptors.satellite_turns is {}: use a metric "
        "that pools an item's turns (official, sample4geo) or satellite_turns: 1",
        o.metric.type, o.descriptors.satellite_turns));
  return m;
}

namespace {

class ProtocolMetric final : public RetrievalMetric {
 public:
  ProtocolMetric(Protocol p, const EvalOptions& o) : protocol_(p), o_(o) {}
  RetrievalMetrics compute(const torch::Tensor& query, const std::vector<int64_t>& query_labels,
                           const torch::Tensor& gallery, const std::vector<int64_t>& gallery_labels) const override {
    return evaluate(query, query_labels, gallery, gallery_labels).metrics;
  }
  using RetrievalMetric::compute;
  EvalReport evaluate(const torch::Tensor& query, const std::vector<int64_t>& query_labels,
                      const torch::Tensor& gallery, const std::vector<int64_t>& gallery_labels) const override {
    return dul::evaluate(query, query_labels, gallery, gallery_labels, protocol_, o_);
  }
  bool pools_variants() const override { return true; }
  // Pooled scores are exact (matmul) whatever the backend: FAISS has no best-over-pairs search.
  EvalReport evaluate_pooled(const torch::Tensor& query, int64_t query_variants,
                             const std::vector<int64_t>& query_labels, const torch::Tensor& gallery,
                             int64_t gallery_variants, const std::vector<int64_t>& gallery_labels) const override {
    return dul::evaluate_pooled(query, query_variants, query_labels, gallery, gallery_variants, gallery_labels,
                                protocol_, o_.scoring);
  }

 private:
  Protocol protocol_;
  EvalOptions o_;
};

std::shared_ptr<RetrievalMetric> protocol_metric(Protocol p, EvalOptions o, const BuildContext& ctx) {
  if (ctx.find<DescriptorsChecked>()) o.check_finite = false;
  return std::make_shared<ProtocolMetric>(p, o);
}

const Registration<MetricFamily, EvalOptions> kOfficial(kOfficialSchema, [](const EvalOptions& o, BuildContext& ctx) {
  return protocol_metric(Protocol::official, o, ctx);
});

const Registration<MetricFamily, EvalOptions> kSample4Geo(kSample4GeoSchema,
                                                          [](const EvalOptions& o, BuildContext& ctx) {
                                                            return protocol_metric(Protocol::sample4geo, o, ctx);
                                                          });

}  // namespace
}  // namespace dul
