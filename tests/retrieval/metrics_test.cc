// The metrics against a straightforward reference (full stable argsort per query, then the
// pseudocode of eval-protocols.md line by line), and the protocol document's hand cases.
#include <gtest/gtest.h>

#include <torch/torch.h>

#include <algorithm>
#include <numeric>
#include <set>

#include <nlohmann/json.hpp>

#include "core/config/component.h"
#include "core/config/yaml_io.h"
#include "core/formats/npy.h"
#include "core/registry/build_context.h"
#include "core/registry/registry.h"
#include "core/runtime/rng.h"
#include "retrieval/evaluator.h"
#include "retrieval/metric_family.h"
#include "retrieval/metrics.h"
#include "retrieval/scoring.h"
#include "tests/test_util.h"

namespace dul {
namespace {

// ---- the reference ---------------------------------------------------------------------------

struct Reference {
  std::vector<double> cmc;  // fractions
  double ap = 0;            // percent
  std::vector<double> ap_per_query;
  std::vector<int64_t> first_per_query;
};

// scores: [nq, n] float32 CPU. Ranking: descending score, ties by ascending gallery index (a
// stable sort of the indices). good = gallery items with the query's label (none for label -1,
// whose items are junk); junk = label -1, plus labels without a query under sample4geo.
Reference reference_eval(const torch::Tensor& scores, const std::vector<int64_t>& ql, const std::vector<int64_t>& gl,
                         Protocol protocol) {
  const int64_t nq = scores.size(0), n = scores.size(1);
  torch::Tensor s = scores.contiguous();
  const std::set<int64_t> query_set(ql.begin(), ql.end());
  std::vector<bool> junk(static_cast<size_t>(n));
  for (int64_t j = 0; j < n; ++j)
    junk[j] = gl[j] == -1 || (protocol == Protocol::sample4geo && query_set.count(gl[j]) == 0);
  std::vector<int64_t> CMC(static_cast<size_t>(n), 0);
  double ap = 0;
  Reference ref;
  for (int64_t q = 0; q < nq; ++q) {
    const float* row = s.data_ptr<float>() + q * n;
    // index = argsort(score)[::-1], stable by gallery index.
    std::vector<int64_t> index(static_cast<size_t>(n));
    std::iota(index.begin(), index.end(), 0);
    std::stable_sort(index.begin(), index.end(), [&](int64_t a, int64_t b) { return row[a] > row[b]; });
    std::set<int64_t> good_index;
    for (int64_t j = 0; j < n; ++j)
      if (gl[j] == ql[q] && ql[q] != -1) good_index.insert(j);
    // compute_mAP(index, good_index, junk_index)
    double ap_tmp = 0;
    std::vector<int64_t> cmc(static_cast<size_t>(n), 0);
    if (good_index.empty()) {
      cmc[0] = -1;
    } else {
      std::vector<int64_t> kept;  // index = index[mask], mask = in1d(index, junk_index, invert=True)
      for (int64_t i : index)
        if (!junk[i]) kept.push_back(i);
      const size_t ngood = good_index.size();
      std::vector<int64_t> rows_good;  // argwhere(in1d(index, good_index))
      for (size_t p = 0; p < kept.size(); ++p)
        if (good_index.count(kept[p])) rows_good.push_back(static_cast<int64_t>(p));
      for (int64_t p = rows_good[0]; p < n; ++p) cmc[p] = 1;
      for (size_t i = 0; i < ngood; ++i) {
        double d_recall = 1.0 / ngood;
        double precision = (i + 1) * 1.0 / (rows_good[i] + 1);
        double old_precision;
        if (rows_good[i] != 0)
          old_precision = i * 1.0 / rows_good[i];
        else
          old_precision = 1.0;
        ap_tmp = ap_tmp + d_recall * (old_precision + precision) / 2;
      }
    }
    ref.ap_per_query.push_back(ap_tmp);
    if (cmc[0] == -1) {
      ref.first_per_query.push_back(-1);
      continue;
    }
    ref.first_per_query.push_back(std::find(cmc.begin(), cmc.end(), 1) - cmc.begin());
    for (int64_t p = 0; p < n; ++p) CMC[p] += cmc[p];
    ap += ap_tmp;
  }
  for (int64_t p = 0; p < n; ++p) ref.cmc.push_back(static_cast<double>(CMC[p]) / nq);
  ref.ap = ap / nq * 100;
  return ref;
}

void expect_matches(const RetrievalMetrics& m, const Reference& ref, const std::string& what) {
  ASSERT_EQ(m.cmc.size(), ref.cmc.size()) << what;
  for (size_t i = 0; i < ref.cmc.size(); ++i) ASSERT_NEAR(m.cmc[i], ref.cmc[i], 1e-6) << what << " CMC[" << i << "]";
  EXPECT_NEAR(m.ap, ref.ap, 1e-6) << what;
  ASSERT_EQ(m.per_query.size(), ref.ap_per_query.size()) << what;
  for (size_t q = 0; q < m.per_query.size(); ++q) {
    ASSERT_EQ(m.per_query[q].first, ref.first_per_query[q]) << what << " query " << q;
    if (m.per_query[q].first >= 0) ASSERT_NEAR(m.per_query[q].ap, ref.ap_per_query[q], 1e-12) << what << " query " << q;
  }
  const size_t n = ref.cmc.size();
  auto at = [&](size_t i) { return 100 * ref.cmc[std::min(i, n - 1)]; };
  EXPECT_NEAR(m.r1, at(0), 1e-6) << what;
  EXPECT_NEAR(m.r5, at(4), 1e-6) << what;
  EXPECT_NEAR(m.r10, at(9), 1e-6) << what;
  EXPECT_NEAR(m.r_top1, at(static_cast<size_t>(top1_percent_index(static_cast<int64_t>(n)))), 1e-6) << what;
}

// ---- random benchmarks with the real structure -----------------------------------------------

struct RankingProblem {
  torch::Tensor q, g;
  std::vector<int64_t> ql, gl;
};

// Places with queries and gallery items, distractor places (gallery only), query places without
// gallery items (no positives), items labelled -1. integer: small integer coordinates (exact
// scores without normalisation, many exact ties, duplicated gallery rows).
RankingProblem make_ranking_problem(int64_t places, int64_t per_place_q, int64_t per_place_g, int64_t distractors,
                                    int64_t d, bool integer, uint64_t seed) {
  torch::manual_seed(seed);
  Rng rng(seed);
  RankingProblem p;
  const int64_t total = places + distractors + 3;
  torch::Tensor centers = torch::randn({total, d});
  std::vector<torch::Tensor> qs, gs;
  auto item = [&](int64_t place) {
    torch::Tensor x = centers[place] + 1.2 * torch::randn({d});
    return integer ? torch::round(2 * x).clamp(-3, 3) : x;
  };
  for (int64_t c = 0; c < places; ++c) {
    const int64_t nq = std::max<int64_t>(1, per_place_q + rng.range(-1, 1));
    for (int64_t i = 0; i < nq; ++i) {
      qs.push_back(item(c));
      p.ql.push_back(100 + c);
    }
    const int64_t ng = std::max<int64_t>(1, per_place_g + rng.range(-1, 1));
    for (int64_t i = 0; i < ng; ++i) {
      gs.push_back(item(c));
      p.gl.push_back(100 + c);
    }
  }
  for (int64_t c = places; c < places + distractors; ++c)
    for (int64_t i = 0; i < per_place_g; ++i) {
      gs.push_back(item(c));
      p.gl.push_back(100 + c);
    }
  // Queries of places with no gallery item, one query labelled -1 (no positives either).
  for (int64_t c = places + distractors; c < total; ++c) {
    qs.push_back(item(c));
    p.ql.push_back(100 + c);
  }
  qs.push_back(item(0));
  p.ql.push_back(-1);
  // Junk items, a few of them close to real places.
  for (int64_t i = 0; i < 1 + static_cast<int64_t>(gs.size()) / 10; ++i) {
    gs.push_back(item(rng.range(0, static_cast<int>(places) - 1)));
    p.gl.push_back(-1);
  }
  if (integer) {
    // Exact duplicates of gallery rows (ties across labels too).
    const size_t ng = gs.size();
    for (size_t i = 0; i < ng / 8; ++i) {
      const size_t src = static_cast<size_t>(rng.range(0, static_cast<int>(ng) - 1));
      gs.push_back(gs[src].clone());
      p.gl.push_back(rng.range(0, 1) ? p.gl[src] : 100 + rng.range(0, static_cast<int>(places + distractors) - 1));
    }
  }
  // Shuffle the gallery so that labels are not in index order.
  std::vector<int64_t> perm(gs.size());
  std::iota(perm.begin(), perm.end(), 0);
  for (size_t i = perm.size(); i > 1; --i)
    std::swap(perm[i - 1], perm[static_cast<size_t>(rng.range(0, static_cast<int>(i) - 1))]);
  std::vector<torch::Tensor> gs2;
  std::vector<int64_t> gl2;
  for (int64_t i : perm) {
    gs2.push_back(gs[i]);
    gl2.push_back(p.gl[i]);
  }
  p.g = torch::stack(gs2);
  p.gl = gl2;
  p.q = torch::stack(qs);
  return p;
}

torch::Tensor reference_scores(const RankingProblem& p, bool normalize) {
  if (!normalize) return torch::mm(p.q, p.g.t());
  return torch::mm(l2_normalize(p.q), l2_normalize(p.g).t());
}

TEST(Metrics, FastPathEqualsTheReferenceOnIntegerDescriptorsWithExactTies) {
  struct Size {
    int64_t places, per_q, per_g, distractors, d;
  };
  for (const Size& s : {Size{3, 2, 1, 1, 2}, Size{10, 5, 1, 4, 3}, Size{12, 1, 6, 5, 4}, Size{40, 6, 3, 15, 6},
                        Size{60, 3, 20, 20, 8}}) {
    RankingProblem p = make_ranking_problem(s.places, s.per_q, s.per_g, s.distractors, s.d, /*integer=*/true,
                                            7 + static_cast<uint64_t>(s.d));
    const torch::Tensor S = reference_scores(p, false);
    // The problem must really hold ties between good and other items.
    for (Protocol protocol : {Protocol::official, Protocol::sample4geo}) {
      const Reference ref = reference_eval(S, p.ql, p.gl, protocol);
      for (int64_t chunk : {0, 1, 7}) {
        for (int threads : {1, 2}) {
          EvalOptions o;
          o.scoring.normalize = false;
          o.scoring.chunk_queries = chunk;
          o.scoring.threads = threads;
          const EvalReport r = evaluate(p.q, p.ql, p.g, p.gl, protocol, o);
          expect_matches(
              r.metrics, ref,
              fmt::format("{} gallery {} chunk {} threads {}", protocol_name(protocol), p.g.size(0), chunk, threads));
        }
      }
    }
  }
}

TEST(Metrics, IntegerProblemsReallyHoldExactTies) {
  RankingProblem p = make_ranking_problem(10, 5, 1, 4, 3, true, 10);
  const torch::Tensor S = reference_scores(p, false);
  int64_t ties = 0;
  for (int64_t q = 0; q < S.size(0); ++q) {
    auto row = std::get<0>(S[q].sort());
    ties += (row.slice(0, 1) == row.slice(0, 0, -1)).sum().item<int64_t>();
  }
  EXPECT_GT(ties, 100);
}

TEST(Metrics, FastPathEqualsTheReferenceOnNormalisedFloatDescriptors) {
  struct Size {
    int64_t places, per_q, per_g, distractors, d;
  };
  for (const Size& s :
       {Size{5, 3, 1, 2, 8}, Size{50, 10, 1, 18, 32}, Size{30, 1, 30, 10, 16}, Size{100, 4, 5, 30, 64}}) {
    RankingProblem p = make_ranking_problem(s.places, s.per_q, s.per_g, s.distractors, s.d, /*integer=*/false,
                                            100 + static_cast<uint64_t>(s.places));
    const torch::Tensor S = reference_scores(p, true);
    for (Protocol protocol : {Protocol::official, Protocol::sample4geo}) {
      const Reference ref = reference_eval(S, p.ql, p.gl, protocol);
      for (int64_t memory_mib : {1, 256}) {
        EvalOptions o;
        o.scoring.memory_mib = memory_mib;
        o.scoring.threads = 2;
        const EvalReport r = evaluate(p.q, p.ql, p.g, p.gl, protocol, o);
        expect_matches(r.metrics, ref,
                       fmt::format("{} gallery {} mib {}", protocol_name(protocol), p.g.size(0), memory_mib));
      }
    }
  }
}

TEST(Metrics, Float64InputsAndLabelTensorsGoThroughTheMetricPlugins) {
  RankingProblem p = make_ranking_problem(20, 3, 2, 6, 16, false, 5);
  for (const char* name : {"official", "sample4geo"}) {
    ComponentConfig spec("metric", "official");
    Field<ComponentConfig>::read(parse_yaml(std::string("type: ") + name + "\nmemory_mib: 1\nthreads: 2\n", "t.yaml"),
                                 spec, "metric");
    BuildContext ctx;
    auto metric = build_component<MetricFamily>(spec, ctx);
    const RetrievalMetrics m = metric->compute(p.q.to(torch::kDouble), torch::tensor(p.ql, torch::kLong),
                                               p.g.to(torch::kDouble), torch::tensor(p.gl, torch::kInt));
    const Reference ref = reference_eval(reference_scores(p, true), p.ql, p.gl, parse_protocol(name));
    EXPECT_NEAR(m.ap, ref.ap, 1e-4) << name;  // float64 inputs are scored in float32
    EXPECT_NEAR(m.r1, 100 * ref.cmc[0], 1e-4) << name;
  }
  ComponentConfig bad("metric", "official");
  EXPECT_THROW(Field<ComponentConfig>::read(parse_yaml("type: official\nmemory_mb: 1\n", "t.yaml"), bad, "metric"),
               ConfigError);
}

// The benchmark's own Python code (tests/reference/u1652_eval.py: evaluate_gpu.py verbatim).
TEST(Metrics, EqualsUniversity1652sPythonCode) {
  if (!test::have_python_torch()) GTEST_SKIP() << "Debian's python3-torch is not installed";
  torch::manual_seed(3);
  const int64_t d = 24, places = 40, distractors = 10;
  torch::Tensor c = torch::randn({places + distractors + 2, d});
  std::vector<torch::Tensor> qs, gs;
  std::vector<int64_t> ql, gl;
  for (int64_t p = 0; p < places + distractors + 2; ++p) {
    for (int64_t i = 0; p < places && i < 4; ++i) {
      qs.push_back(c[p] + torch::randn({d}));
      ql.push_back(p);
    }
    for (int64_t i = 0; p < places + distractors && i < (p < places ? 5 : 4); ++i) {
      gs.push_back(c[p] + torch::randn({d}));
      gl.push_back(p);
    }
    if (p >= places + distractors) {
      qs.push_back(c[p] + torch::randn({d}));
      ql.push_back(p);
    }  // no positives
  }
  for (int64_t i = 0; i < 10; ++i) {
    gs.push_back(c[i] + torch::randn({d}));
    gl.push_back(-1);
  }
  const torch::Tensor q = torch::stack(qs).contiguous(), g = torch::stack(gs).contiguous();
  ASSERT_EQ(g.size(0), 250);  // R@top1% reads CMC[round(2.5)] = CMC[2]
  test::TempDir dir;
  write_npy_f32(dir.file("q.npy"), q.data_ptr<float>(), {q.size(0), d});
  write_npy_f32(dir.file("g.npy"), g.data_ptr<float>(), {g.size(0), d});
  write_npy_i64(dir.file("ql.npy"), ql.data(), {static_cast<int64_t>(ql.size())});
  write_npy_i64(dir.file("gl.npy"), gl.data(), {static_cast<int64_t>(gl.size())});
  for (Protocol protocol : {Protocol::official, Protocol::sample4geo}) {
    const std::string out = dir.file(std::string(protocol_name(protocol)) + ".json");
    ASSERT_EQ(test::run_reference("u1652_eval.py", {dir.file("q.npy"), dir.file("ql.npy"), dir.file("g.npy"),
                                                    dir.file("gl.npy"), protocol_name(protocol), out}),
              0);
    const auto want = nlohmann::json::parse(test::read_text(out));
    const RetrievalMetrics m = evaluate(q, ql, g, gl, protocol).metrics;
    const std::string what = protocol_name(protocol);
    EXPECT_EQ(m.top1_index, want["top1_index"].get<int64_t>()) << what;
    EXPECT_NEAR(m.r1, want["R@1"].get<double>(), 1e-4) << what;  // the reference divides in float32
    EXPECT_NEAR(m.r5, want["R@5"].get<double>(), 1e-4) << what;
    EXPECT_NEAR(m.r10, want["R@10"].get<double>(), 1e-4) << what;
    EXPECT_NEAR(m.r_top1, want["R@top1"].get<double>(), 1e-4) << what;
    EXPECT_NEAR(m.ap, want["AP"].get<double>(), 1e-9) << what;
    const auto& cmc = want["cmc"];
    ASSERT_EQ(cmc.size(), m.cmc.size());
    for (size_t i = 0; i < m.cmc.size(); ++i) ASSERT_NEAR(m.cmc[i], cmc[i].get<double>(), 1e-6) << what << " " << i;
    EXPECT_LT(m.valid_queries, m.queries);
  }
}

// ---- the protocol document's hand cases -----------------------------------------------------

// One query of value 1 against 1-D gallery "descriptors" that are the scores themselves.
RetrievalMetrics one_query(const std::vector<float>& scores, const std::vector<int64_t>& gl, int64_t ql = 1,
                           Protocol protocol = Protocol::official) {
  EvalOptions o;
  o.scoring.normalize = false;
  torch::Tensor g = torch::tensor(scores).unsqueeze(1);
  return evaluate(torch::ones({1, 1}), {ql}, g, gl, protocol, o).metrics;
}

TEST(Metrics, OnePositiveAtRankR) {
  for (int r = 0; r < 8; ++r) {
    std::vector<float> s;
    std::vector<int64_t> gl;
    for (int j = 0; j < 12; ++j) {
      s.push_back(1.0f - 0.05f * static_cast<float>(j));
      gl.push_back(j == r ? 1 : 2 + j);
    }
    const RetrievalMetrics m = one_query(s, gl);
    const double want = r == 0 ? 1.0 : 1.0 / (2.0 * (r + 1));
    EXPECT_DOUBLE_EQ(m.ap, 100 * want) << r;
    EXPECT_EQ(m.per_query[0].first, r);
    EXPECT_DOUBLE_EQ(m.r1, r == 0 ? 100 : 0);
    EXPECT_DOUBLE_EQ(m.r5, r < 5 ? 100 : 0);
    EXPECT_DOUBLE_EQ(m.r10, 100);
  }
  EXPECT_DOUBLE_EQ(query_result({1}).ap, 0.25);
  EXPECT_DOUBLE_EQ(query_result({0}).ap, 1.0);
}

TEST(Metrics, TwoPositivesAtRanksZeroAndTwo) {
  const RetrievalMetrics m = one_query({0.9f, 0.8f, 0.7f, 0.6f}, {1, 5, 1, 6});
  const double want = 0.5 * (1 + 1) / 2 + 0.5 * (1.0 / 2 + 2.0 / 3) / 2;
  EXPECT_DOUBLE_EQ(m.ap, 100 * want);
  EXPECT_DOUBLE_EQ(query_result({0, 2}).ap, want);
}

TEST(Metrics, AJunkItemRankedBeforeThePositiveMovesItUp) {
  const RetrievalMetrics plain = one_query({0.9f, 0.8f, 0.7f}, {3, 2, 1});
  EXPECT_EQ(plain.per_query[0].first, 2);
  EXPECT_NEAR(plain.ap, 100.0 / 6, 1e-12);
  const RetrievalMetrics junk = one_query({0.9f, 0.8f, 0.7f}, {-1, 2, 1});
  EXPECT_EQ(junk.per_query[0].first, 1);
  EXPECT_DOUBLE_EQ(junk.ap, 25);
  EXPECT_EQ(junk.gallery_junk, 1);
  EXPECT_EQ(junk.cmc.size(), 3u);  // CMC keeps the original gallery length
  EXPECT_DOUBLE_EQ(junk.cmc[2], 1.0);
  // sample4geo: label 2 has no query, so it is junk too and the positive comes first.
  const RetrievalMetrics s4g = one_query({0.9f, 0.8f, 0.7f}, {-1, 2, 1}, 1, Protocol::sample4geo);
  EXPECT_EQ(s4g.per_query[0].first, 0);
  EXPECT_DOUBLE_EQ(s4g.ap, 100);
  EXPECT_EQ(s4g.gallery_junk, 2);
}

TEST(Metrics, ExactTiesAreBrokenByAscendingGalleryIndex) {
  // The good item at index 2 ties with index 0 (before it) and index 3 (after it).
  EXPECT_EQ(one_query({0.5f, 0.9f, 0.5f, 0.5f}, {7, 8, 1, 9}).per_query[0].first, 2);
  EXPECT_EQ(one_query({0.5f, 0.9f, 0.5f, 0.5f}, {1, 8, 7, 9}).per_query[0].first, 1);
  // Two tied goods keep their index order among themselves.
  EXPECT_DOUBLE_EQ(one_query({0.5f, 0.5f, 0.5f}, {1, 2, 1}).ap, 100 * (0.5 * (1 + 1) / 2 + 0.5 * (0.5 + 2.0 / 3) / 2));
}

TEST(Metrics, QueriesWithoutPositivesCountInTheDenominatorOnly) {
  EvalOptions o;
  o.scoring.normalize = false;
  torch::Tensor g = torch::tensor({0.9f, 0.8f}).unsqueeze(1);
  const RetrievalMetrics m = evaluate(torch::ones({2, 1}), {1, 42}, g, {1, 2}, Protocol::official, o).metrics;
  EXPECT_EQ(m.queries, 2);
  EXPECT_EQ(m.valid_queries, 1);
  EXPECT_EQ(m.per_query[1].first, -1);
  EXPECT_DOUBLE_EQ(m.r1, 50);  // the skipped query adds 0 (not -1) to CMC's sum, and 1 to its count
  EXPECT_DOUBLE_EQ(m.cmc[1], 0.5);
  EXPECT_DOUBLE_EQ(m.ap, 50);
}

TEST(Metrics, TopOnePercentIndexUsesPythonRounding) {
  EXPECT_EQ(top1_percent_index(951), 10);
  EXPECT_EQ(top1_percent_index(51355), 514);
  EXPECT_EQ(top1_percent_index(200), 2);
  EXPECT_EQ(top1_percent_index(10000), 100);
  // Half to even, as Python 3's round().
  EXPECT_EQ(top1_percent_index(50), 0);
  EXPECT_EQ(top1_percent_index(150), 2);
  EXPECT_EQ(top1_percent_index(250), 2);
  EXPECT_EQ(top1_percent_index(350), 4);
  EXPECT_EQ(top1_percent_index(450), 4);
  EXPECT_EQ(top1_percent_index(1050), 10);
  EXPECT_EQ(top1_percent_index(80), 1);
  EXPECT_EQ(top1_percent_index(4000), 40);
}

TEST(Metrics, ShortGalleriesClampRecallAtK) {
  const RetrievalMetrics m = one_query({0.9f, 0.8f, 0.7f}, {3, 2, 1});
  EXPECT_DOUBLE_EQ(m.r1, 0);
  EXPECT_DOUBLE_EQ(m.r5, 100);  // CMC[4] does not exist: the last entry, CMC[2]
  EXPECT_DOUBLE_EQ(m.r10, 100);
  EXPECT_EQ(m.top1_index, 0);
}

}  // namespace
}  // namespace dul
