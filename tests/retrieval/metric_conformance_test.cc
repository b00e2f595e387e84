// Every metric the sources register, built from its defaults: what any retrieval protocol must
// give. Perfect descriptors score 100; the gallery's order changes nothing; a query whose place
// has no gallery item counts in the denominator only; one swapped pair of descriptors lowers
// R@1 by exactly that query's share.
#include <gtest/gtest.h>

#include <torch/torch.h>

#include <set>
#include <string>
#include <vector>

#include "core/registry/build_context.h"
#include "core/registry/registry.h"
#include "retrieval/metric_family.h"
#include "retrieval/metrics.h"
#include "tests/test_util.h"

namespace dul {
namespace {

std::shared_ptr<RetrievalMetric> make_metric(const std::string& name) {
  BuildContext ctx;
  return build_component<MetricFamily>(ComponentConfig("metric", name), ctx);
}

// One descriptor per place, each its own axis: query i matches gallery item i exactly.
torch::Tensor axes(int64_t n, int64_t d) { return torch::eye(n, d); }

TEST(MetricConformance, EveryRegisteredMetricKeepsTheProtocolsInvariants) {
  const std::set<std::string> names = test::registrations_in_sources().at("metric");
  ASSERT_GE(names.size(), 2u);
  const int64_t n = 8;
  std::vector<int64_t> labels(n);
  for (int64_t i = 0; i < n; ++i) labels[static_cast<size_t>(i)] = 100 + i;
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    auto metric = make_metric(name);
    const torch::Tensor q = axes(n, 16), g = axes(n, 16);

    const RetrievalMetrics perfect = metric->compute(q, labels, g, labels);
    EXPECT_EQ(perfect.queries, n);
    EXPECT_EQ(perfect.valid_queries, n);
    EXPECT_NEAR(perfect.r1, 100.0, 1e-9);
    EXPECT_NEAR(perfect.ap, 100.0, 1e-9);
    EXPECT_NEAR(perfect.recall_at(5), 100.0, 1e-9);

    // The gallery in reverse order: the same scores.
    const torch::Tensor order = torch::arange(n - 1, -1, -1);
    std::vector<int64_t> reversed(labels.rbegin(), labels.rend());
    const RetrievalMetrics flipped = metric->compute(q, labels, g.index_select(0, order), reversed);
    EXPECT_NEAR(flipped.r1, perfect.r1, 1e-9);
    EXPECT_NEAR(flipped.ap, perfect.ap, 1e-9);

    // Query 0 looks like place 1: one query of n misses at rank 1, and finds its own at rank 2.
    torch::Tensor confused = q.clone();
    confused[0] = q[1] * 0.9 + q[0] * 0.1;
    const RetrievalMetrics one_off = metric->compute(confused, labels, g, labels);
    EXPECT_NEAR(one_off.r1, 100.0 * (n - 1) / n, 1e-9);
    EXPECT_NEAR(one_off.recall_at(2), 100.0, 1e-9);
    EXPECT_LT(one_off.ap, perfect.ap);

    // A query of a place the gallery lacks: in the denominator, never a hit.
    std::vector<int64_t> with_stranger = labels;
    with_stranger[0] = 999;
    const RetrievalMetrics stranger = metric->compute(q, with_stranger, g, labels);
    EXPECT_EQ(stranger.queries, n);
    EXPECT_EQ(stranger.valid_queries, n - 1);
    EXPECT_NEAR(stranger.r1, 100.0 * (n - 1) / n, 1e-9);
  }
}

}  // namespace
}  // namespace dul
