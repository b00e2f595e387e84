// The `metric` family: one plugin per protocol, its keys the evaluation settings (EvalOptions).
//
//   metric: {type: official, backend: matmul, memory_mib: 512}
#include "core/registry/build_context.h"
#include "core/registry/registry.h"
#include "retrieval/eval_options.h"
#include "retrieval/evaluator.h"
#include "retrieval/metrics.h"

namespace dul {
namespace {

class ProtocolMetric final : public RetrievalMetric {
 public:
  ProtocolMetric(Protocol p, EvalOptions o) : protocol_(p), o_(std::move(o)) {}
  Protocol protocol() const override { return protocol_; }
  RetrievalMetrics compute(const torch::Tensor& query, const std::vector<int64_t>& query_labels,
                           const torch::Tensor& gallery, const std::vector<int64_t>& gallery_labels) const override {
    return evaluate(query, query_labels, gallery, gallery_labels, protocol_, o_).metrics;
  }
  using RetrievalMetric::compute;

 private:
  Protocol protocol_;
  EvalOptions o_;
};

const Registration<MetricFamily, EvalOptions> kOfficial(kOfficialSchema, [](const EvalOptions& o, BuildContext&) {
  return std::make_shared<ProtocolMetric>(Protocol::official, o);
});

const Registration<MetricFamily, EvalOptions> kSample4Geo(kSample4GeoSchema, [](const EvalOptions& o, BuildContext&) {
  return std::make_shared<ProtocolMetric>(Protocol::sample4geo, o);
});

}  // namespace
}  // namespace dul
