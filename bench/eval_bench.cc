// Evaluation time at University-1652's real sizes (D = 4,096, the flattened VAE latent at
// 256x256), random descriptors with the benchmark's label structure:
//   drone -> satellite   37,855 queries (701 places, 54 images each, 55 for one) x 951 satellites
//                        (701 + 250 distractor places)
//   satellite -> drone   701 queries x 51,355 drone images (951 places)
// The baseline is one bare matrix multiply of the same shape (the scores alone). Against it:
// the fast path (chunked matmul + rank counting, exact CMC and AP) and the straightforward
// per-query implementation of the reference code (one matrix-vector product, a full stable
// argsort, junk removal, AP), timed on a subset of the queries and extrapolated.
#include <chrono>
#include <numeric>

#include <fmt/format.h>
#include <torch/torch.h>

#include "bench/bench_util.h"
#include "retrieval/evaluator.h"
#include "retrieval/scoring.h"

using namespace dul;

namespace {

// Place p has `per` items (one more for place 0), descriptors = center + noise.
void make_side(const torch::Tensor& centers, int64_t places, int64_t per, float noise, torch::Tensor& x,
               std::vector<int64_t>& labels) {
  labels.clear();
  for (int64_t p = 0; p < places; ++p)
    for (int64_t i = 0; i < per + (p == 0 ? 1 : 0); ++i) labels.push_back(p);
  const torch::Tensor idx = torch::tensor(labels, torch::kLong);
  x = centers.index_select(0, idx);
  x.add_(torch::randn_like(x), noise);
}

// The reference's loop, one query at a time.
double per_query_reference(const torch::Tensor& qn, const std::vector<int64_t>& ql, const torch::Tensor& gn,
                           const std::vector<int64_t>& gl, int64_t count) {
  double ap_sum = 0;
  const int64_t n = gn.size(0);
  std::vector<int64_t> cmc_sum(static_cast<size_t>(n), 0);
  for (int64_t q = 0; q < count; ++q) {
    const torch::Tensor score = torch::mv(gn, qn[q]);
    const torch::Tensor index = std::get<1>(torch::sort(score, /*stable=*/true, /*dim=*/0, /*descending=*/true));
    const int64_t* ix = index.data_ptr<int64_t>();
    std::vector<int64_t> rows_good;
    int64_t pos = 0;
    for (int64_t i = 0; i < n; ++i) {
      const int64_t l = gl[static_cast<size_t>(ix[i])];
      if (l == -1) continue;  // junk
      if (l == ql[static_cast<size_t>(q)]) rows_good.push_back(pos);
      ++pos;
    }
    if (rows_good.empty()) continue;
    for (int64_t p = rows_good[0]; p < n; ++p) ++cmc_sum[static_cast<size_t>(p)];
    ap_sum += query_result(rows_good).ap;
  }
  return ap_sum;
}

void run_direction(const std::string& title, const torch::Tensor& q, const std::vector<int64_t>& ql,
                   const torch::Tensor& g, const std::vector<int64_t>& gl, int64_t subset) {
  fmt::print("{}: {} queries x {} gallery, D = {}\n", title, q.size(0), g.size(0), q.size(1));
  torch::Tensor bare_out;
  auto bare = bench::measure([&] { bare_out = torch::mm(q, g.t()); }, 0.0, 2);
  bare_out = torch::Tensor();
  bench::report("  baseline: one bare matmul (scores only)", bare, nullptr);

  EvalReport r;
  auto fast = bench::measure([&] { r = evaluate(q, ql, g, gl, Protocol::official); }, 0.0, 2);
  bench::report("  fast path: evaluate (matmul backend)", fast, &bare,
                fmt::format("R@1 {:.2f} AP {:.2f}", r.metrics.r1, r.metrics.ap));
  std::string steps;
  for (const auto& [name, s] : r.timings_s) steps += fmt::format(" {} {:.3f} s", name, s);
  fmt::print("    last run:{}\n", steps);

  const torch::Tensor qn = l2_normalize(q), gn = l2_normalize(g);
  const auto t0 = std::chrono::steady_clock::now();
  per_query_reference(qn, ql, gn, gl, subset);
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double total = dt / static_cast<double>(subset) * static_cast<double>(q.size(0));
  bench::Timing per{total, total, 1};
  bench::report("  straightforward per-query (extrapolated)", per, &bare,
                fmt::format("timed on {} of {} queries ({:.3f} s), scaled", subset, q.size(0), dt));
  fmt::print("  fast path is {:.1f}x faster than the per-query implementation\n", total / fast.median_s);
}

}  // namespace

int main() {
  const int threads = bench::setup_threads();
  fmt::print("eval_bench: {} threads, LibTorch {} intra-op threads\n", threads, at::get_num_threads());
  torch::manual_seed(0);
  const int64_t d = 4096, places = 701, gallery_places = 951, per = 54;
  const torch::Tensor centers = torch::randn({gallery_places, d});
  {
    torch::Tensor drones, sats;
    std::vector<int64_t> dl, sl;
    make_side(centers, places, per, 5.0f, drones, dl);
    sl.resize(static_cast<size_t>(gallery_places));
    std::iota(sl.begin(), sl.end(), 0);
    sats = centers + 5.0f * torch::randn_like(centers);
    run_direction("drone -> satellite", drones, dl, sats, sl, 1000);
  }
  {
    torch::Tensor drones;
    std::vector<int64_t> dl, sl(static_cast<size_t>(places));
    make_side(centers, gallery_places, per, 5.0f, drones, dl);
    std::iota(sl.begin(), sl.end(), 0);
    const torch::Tensor sats = centers.slice(0, 0, places) + 5.0f * torch::randn({places, d});
    run_direction("satellite -> drone", sats, sl, drones, dl, 24);
  }
  return 0;
}
