// The `metric` plugin family: what `dul eval`, select-t, the validation hook and
// eval-descriptors score with (`eval.metric: {type: NAME, ...}`). A metric takes query and
// gallery descriptors ([N, D], any float dtype, CPU or CUDA) and their labels and gives the
// benchmarks' numbers (R@K, AP). The built-in ones are the two protocols with their evaluation
// settings (retrieval/metric_plugins.cc); a new one is one source file with a Registration.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <torch/types.h>

#include "retrieval/eval_options.h"
#include "retrieval/evaluator.h"
#include "retrieval/metrics.h"

namespace dul {

class RetrievalMetric {
 public:
  virtual ~RetrievalMetric() = default;
  virtual RetrievalMetrics compute(const torch::Tensor& query, const std::vector<int64_t>& query_labels,
                                   const torch::Tensor& gallery, const std::vector<int64_t>& gallery_labels) const = 0;
  RetrievalMetrics compute(const torch::Tensor& query, const torch::Tensor& query_labels, const torch::Tensor& gallery,
                           const torch::Tensor& gallery_labels) const {
    return compute(query, labels_from_tensor(query_labels, "query labels"), gallery,
                   labels_from_tensor(gallery_labels, "gallery labels"));
  }

  // The metrics with how they were computed (backend, timings), for the reports. Default:
  // compute()'s metrics, timed, marked as scored by the metric's own means.
  virtual EvalReport evaluate(const torch::Tensor& query, const std::vector<int64_t>& query_labels,
                              const torch::Tensor& gallery, const std::vector<int64_t>& gallery_labels) const;

  // Items with several descriptors each (row i * variants + v: one image at several turns,
  // retrieval/turns.h), scored by their best pair, where pools_variants(). Default: an Error
  // saying this metric takes one descriptor per item (eval.descriptors.satellite_turns: 1).
  virtual bool pools_variants() const { return false; }
  virtual EvalReport evaluate_pooled(const torch::Tensor& query, int64_t query_variants,
                                     const std::vector<int64_t>& query_labels, const torch::Tensor& gallery,
                                     int64_t gallery_variants, const std::vector<int64_t>& gallery_labels) const;
};

// What a metric's host may tell every metric (no Wiring needed): the descriptors were checked
// for NaN and infinities already (dul eval-descriptors does while loading, naming the file),
// so the metric may skip that pass.
struct DescriptorsChecked {
  static constexpr const char* what = "descriptors checked for NaN and infinities by the host";
  static constexpr bool from_host = true;
};

// The metric `o.metric` names, built; an Error before any descriptor is computed when the
// descriptors will have variants (satellite_turns > 1) the metric cannot pool.
std::shared_ptr<RetrievalMetric> build_metric(const DatasetEvalOptions& o);

struct MetricFamily {
  using Product = RetrievalMetric;
  static constexpr const char* name = "metric";
};

}  // namespace dul
