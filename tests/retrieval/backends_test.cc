// Top-k lists and the FAISS backends against the matmul path, and the descriptor files.
#include <gtest/gtest.h>

#include <torch/torch.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/formats/npy.h"
#include "retrieval/descriptor_io.h"
#include "retrieval/evaluator.h"
#include "retrieval/faiss_backend.h"
#include "retrieval/scoring.h"
#include "retrieval/topk_metrics.h"
#include "tests/test_util.h"

namespace dul {
namespace {

struct Problem {
  torch::Tensor q, g;
  std::vector<int64_t> ql, gl;
};

// University-1652-like: `places` query places with `per_q` queries and `per_g` gallery items each,
// `distractors` gallery-only places; random float descriptors (no exact ties).
Problem make_problem(int64_t places, int64_t per_q, int64_t per_g, int64_t distractors, int64_t d, uint64_t seed) {
  torch::manual_seed(seed);
  Problem p;
  torch::Tensor c = torch::randn({places + distractors, d});
  std::vector<torch::Tensor> qs, gs;
  for (int64_t k = 0; k < places + distractors; ++k) {
    for (int64_t i = 0; k < places && i < per_q; ++i) {
      qs.push_back(c[k] + torch::randn({d}));
      p.ql.push_back(k);
    }
    for (int64_t i = 0; i < per_g; ++i) {
      gs.push_back(c[k] + torch::randn({d}));
      p.gl.push_back(k);
    }
  }
  p.q = torch::stack(qs);
  p.g = torch::stack(gs);
  return p;
}

void expect_same_metrics(const RetrievalMetrics& a, const RetrievalMetrics& b, const std::string& what) {
  ASSERT_EQ(a.cmc.size(), b.cmc.size());
  for (size_t i = 0; i < a.cmc.size(); ++i) ASSERT_NEAR(a.cmc[i], b.cmc[i], 1e-9) << what << " CMC[" << i << "]";
  EXPECT_NEAR(a.ap, b.ap, 1e-9) << what;
  EXPECT_NEAR(a.r_top1, b.r_top1, 1e-9) << what;
  for (size_t q = 0; q < a.per_query.size(); ++q)
    ASSERT_EQ(a.per_query[q].first, b.per_query[q].first) << what << " query " << q;
}

TEST(TopK, MatmulListsFollowTheRankingRuleAndGiveExactMetrics) {
  // Integer scores: exact ties, broken by ascending index.
  torch::Tensor g = torch::tensor({2.f, 3.f, 2.f, 1.f, 3.f, 2.f}).unsqueeze(1);
  ScoringOptions o;
  o.normalize = false;
  const TopK t = topk_matmul(torch::ones({1, 1}), ScoredGallery{g, {}}, 4, o);
  EXPECT_EQ(t.ids, (std::vector<int64_t>{1, 4, 0, 2}));
  EXPECT_EQ(t.scores, (std::vector<float>{3, 3, 2, 2}));
  // A list longer than the gallery ends in -1.
  const TopK all = topk_matmul(torch::ones({1, 1}), ScoredGallery{g, {}}, 8, o);
  EXPECT_EQ(all.ids[6], -1);
  EXPECT_EQ(all.ids[7], -1);

  Problem p = make_problem(30, 4, 3, 10, 16, 3);
  const LabelIndex li = build_label_index(p.ql, p.gl, Protocol::official);
  ScoringOptions so;
  const ScoredGallery pg{junk_free_gallery(p.g, li, true), {}};
  const int64_t n = pg.size();
  std::vector<int64_t> incomplete;
  const TopK full = topk_matmul(p.q, pg, n, so);
  auto from_lists = reduce_results(results_from_topk(full, p.ql, li, &incomplete), li, Protocol::official);
  EXPECT_TRUE(incomplete.empty());
  auto exact = reduce_results(rank_queries(p.q, p.ql, scored_gallery(p.g, true), li, so), li, Protocol::official);
  expect_same_metrics(from_lists, exact, "full lists");
  // Short lists: CMC below k is exact, AP optimistic; the queries with missing positives are listed.
  const TopK short_lists = topk_matmul(p.q, pg, 2, so);
  incomplete.clear();
  auto truncated = reduce_results(results_from_topk(short_lists, p.ql, li, &incomplete), li, Protocol::official);
  EXPECT_FALSE(incomplete.empty());
  EXPECT_NEAR(truncated.cmc[0], exact.cmc[0], 1e-12);
  EXPECT_NEAR(truncated.cmc[1], exact.cmc[1], 1e-12);
  EXPECT_GE(truncated.ap, exact.ap - 1e-9);
  EXPECT_DOUBLE_EQ(topk_recall(short_lists, short_lists), 1.0);
}

TEST(Faiss, UnavailableBackendsSaySo) {
  if (faiss_available()) GTEST_SKIP() << "built with FAISS";
  Problem p = make_problem(3, 1, 1, 0, 4, 1);
  EvalOptions o;
  o.backend = Backend::faiss_flat;
  try {
    evaluate(p.q, p.ql, p.g, p.gl, Protocol::official, o);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not built with FAISS"), std::string::npos) << e.what();
  }
}

TEST(Faiss, FlatIndexEqualsTheMatmulPath) {
  if (!faiss_available()) GTEST_SKIP() << "not built with FAISS";
  for (Protocol protocol : {Protocol::official, Protocol::sample4geo}) {
    for (int64_t per_g : {1, 6}) {
      Problem p = make_problem(60, 5, per_g, 20, 32, 11 + static_cast<uint64_t>(per_g));
      const std::string what = fmt::format("{} per_g {}", protocol_name(protocol), per_g);
      // Same top-k lists, in the same order.
      const LabelIndex li = build_label_index(p.ql, p.gl, protocol);
      ScoringOptions so;
      const torch::Tensor pg = junk_free_gallery(p.g, li, true);
      const TopK a = faiss_search(FaissIndexKind::flat, p.q, pg, 25, FaissOptions{}, so);
      const TopK b = topk_matmul(p.q, ScoredGallery{pg, {}}, 25, so);
      // FAISS's BLAS and LibTorch's round the same cosine differently by an ulp or so: only
      // entries within 1e-6 of a neighbour may swap (about one in a thousand here).
      int64_t ambiguous = 0;
      for (int64_t q = 0; q < a.queries; ++q) {
        for (int64_t i = 0; i < a.k; ++i) {
          const size_t e = static_cast<size_t>(q * a.k + i);
          ASSERT_NEAR(a.scores[e], b.scores[e], 1e-5) << what;
          const bool near_prev = i > 0 && b.scores[e - 1] - b.scores[e] < 1e-6;
          const bool near_next = i + 1 < a.k && b.scores[e] - b.scores[e + 1] < 1e-6;
          if (near_prev || near_next) {
            ++ambiguous;
            continue;
          }
          ASSERT_EQ(a.ids[e], b.ids[e]) << what << " query " << q << " rank " << i;
        }
      }
      EXPECT_LT(ambiguous, static_cast<int64_t>(a.ids.size()) / 100) << what;
      // Same metrics, with lists long enough and with short lists re-scored.
      const EvalReport exact = evaluate(p.q, p.ql, p.g, p.gl, protocol);
      for (int64_t k : {0, 3}) {
        EvalOptions o;
        o.backend = Backend::faiss_flat;
        o.k = k;
        const EvalReport r = evaluate(p.q, p.ql, p.g, p.gl, protocol, o);
        expect_same_metrics(r.metrics, exact.metrics, what + fmt::format(" k {}", k));
        if (k == 3 && per_g == 6) EXPECT_GT(r.rescored_queries, 0) << what;
        EXPECT_EQ(r.rescored_queries, r.incomplete_queries) << what;
        if (k == 0 && per_g == 1) EXPECT_EQ(r.incomplete_queries, 0) << what;
      }
      // Truncated short lists: exact CMC below k, optimistic AP.
      EvalOptions t;
      t.backend = Backend::faiss_flat;
      t.k = 3;
      t.beyond_k = BeyondK::truncate;
      const EvalReport tr = evaluate(p.q, p.ql, p.g, p.gl, protocol, t);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(tr.metrics.cmc[i], exact.metrics.cmc[i], 1e-12) << what;
      EXPECT_GE(tr.metrics.ap, exact.metrics.ap - 1e-9) << what;
      EXPECT_EQ(tr.rescored_queries, 0);
    }
  }
}

TEST(Faiss, ApproximateIndexesReportTheirRecall) {
  if (!faiss_available()) GTEST_SKIP() << "not built with FAISS";
  Problem p = make_problem(80, 3, 2, 40, 32, 21);
  const EvalReport exact = evaluate(p.q, p.ql, p.g, p.gl, Protocol::official);
  EvalOptions ivf;
  ivf.backend = Backend::faiss_ivf;
  ivf.faiss.nlist = 4;
  ivf.faiss.nprobe = 4;  // every cell: exhaustive, so exact
  const EvalReport all_cells = evaluate(p.q, p.ql, p.g, p.gl, Protocol::official, ivf);
  EXPECT_NEAR(all_cells.index_recall, 1.0, 1e-12);
  expect_same_metrics(all_cells.metrics, exact.metrics, "ivf, every cell");
  ivf.faiss.nprobe = 1;
  ivf.beyond_k = BeyondK::truncate;
  const EvalReport one_cell = evaluate(p.q, p.ql, p.g, p.gl, Protocol::official, ivf);
  EXPECT_GT(one_cell.index_recall, 0.1);
  EXPECT_LT(one_cell.index_recall, 1.0);
  EvalOptions hnsw;
  hnsw.backend = Backend::faiss_hnsw;
  hnsw.faiss.hnsw_m = 16;
  hnsw.faiss.ef_search = 256;
  const EvalReport h = evaluate(p.q, p.ql, p.g, p.gl, Protocol::official, hnsw);
  EXPECT_GT(h.index_recall, 0.9);
  EXPECT_LE(h.index_recall, 1.0);
  EXPECT_NEAR(h.metrics.r1, exact.metrics.r1, 5.0);
}

TEST(DescriptorFiles, ReadFloat32AndFloat64AndNameTheFileOnErrors) {
  test::TempDir d;
  const std::vector<float> x = {1, 2, 3, 4, 5, 6};
  write_npy_f32(d.file("a.npy"), x.data(), {2, 3});
  torch::Tensor a = load_descriptors(d.file("a.npy"));
  EXPECT_EQ(a.sizes(), (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(a[1][2].item<float>(), 6.0f);
  // float64: hand-made header.
  std::string h = "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2), }";
  h.append(128 - 10 - h.size() - 1, ' ');
  h += '\n';
  std::string bytes = std::string("\x93NUMPY\x01\x00", 8) + static_cast<char>(h.size()) + '\0' + h;
  const double dv[2] = {0.5, -2.0};
  bytes.append(reinterpret_cast<const char*>(dv), sizeof dv);
  test::write_bytes(d.file("b.npy"), bytes);
  torch::Tensor b = load_descriptors(d.file("b.npy"));
  EXPECT_EQ(b.scalar_type(), torch::kFloat);
  EXPECT_EQ(b[0][1].item<float>(), -2.0f);

  auto expect_error = [](const std::string& path, const std::string& part, bool labels = false) {
    try {
      if (labels)
        load_labels(path);
      else
        load_descriptors(path);
      ADD_FAILURE() << "no error for " << path;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  write_npy_f32(d.file("flat.npy"), x.data(), {6});
  expect_error(d.file("flat.npy"), d.file("flat.npy") + ": descriptors must be a 2-D array [N, D], got shape (6)");
  std::vector<float> nan = x;
  nan[4] = std::numeric_limits<float>::quiet_NaN();
  write_npy_f32(d.file("nan.npy"), nan.data(), {3, 2});
  expect_error(d.file("nan.npy"), d.file("nan.npy") + ": descriptor row 2 holds a NaN");
  const std::vector<int64_t> ints = {1, 2};
  write_npy_i64(d.file("ints.npy"), ints.data(), {1, 2});
  expect_error(d.file("ints.npy"), "must be float32 or float64");
  expect_error(d.file("missing.npy"), d.file("missing.npy") + ": cannot open");

  // Labels: .npy integers (1-D or a column) or text.
  write_npy_i64(d.file("l.npy"), ints.data(), {2});
  EXPECT_EQ(load_labels(d.file("l.npy")), ints);
  write_npy_i64(d.file("col.npy"), ints.data(), {2, 1});
  EXPECT_EQ(load_labels(d.file("col.npy")), ints);
  test::write_text(d.file("l.txt"), "# labels\n7\n-1\n\n 12 \n");
  EXPECT_EQ(load_labels(d.file("l.txt")), (std::vector<int64_t>{7, -1, 12}));
  test::write_text(d.file("bad.txt"), "7\nseven\n");
  expect_error(d.file("bad.txt"), d.file("bad.txt") + ":2: expected one integer label per line, found 'seven'", true);
  write_npy_f32(d.file("fl.npy"), x.data(), {6});
  expect_error(d.file("fl.npy"), "labels must have an integer dtype", true);
  write_npy_i64(d.file("wide.npy"), ints.data(), {1, 2});
  expect_error(d.file("wide.npy"), "labels must be a 1-D array", true);
}

}  // namespace
}  // namespace dul
