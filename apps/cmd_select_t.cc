// dul select-t [CFG.yaml] [key=value ...] --checkpoint CKPT | --bundle DIR [--t 0,100,...] [--json OUT]
// The paper picks the query descriptors' noise step t* on validation: this scores each t on the
// held-out places (data.val_places; --split eval only to study the curve) and names the best by
// drone -> satellite R@1, then AP. The satellite descriptors do not depend on t: computed once.
#include <sstream>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "apps/cmd_select_t.h"
#include "apps/model_source.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/train/signals.h"
#include "retrieval/dataset_eval.h"

namespace dul::apps {

namespace {

std::vector<int64_t> parse_steps(const std::string& list, int64_t T) {
  std::vector<int64_t> out;
  if (list.empty()) {
    for (int64_t k = 0; k < 10; ++k) out.push_back(k * T / 10);
    return out;
  }
  std::stringstream in(list);
  std::string tok;
  while (std::getline(in, tok, ',')) {
    size_t used = 0;
    int64_t t = -1;
    try {
      t = std::stoll(tok, &used);
    } catch (const std::exception&) {
    }
    if (used != tok.size() || t < 0 || t >= T)
      throw ConfigError(fmt::format("--t: '{}' is not a step in [0, {})", tok, T));
    out.push_back(t);
  }
  return out;
}

}  // namespace

Runner setup_select_t(CLI::App& sub) {
  struct Args {
    ModelSourceArgs src;
    std::string steps, json, split = "val";
  };
  auto a = std::make_shared<Args>();
  add_model_source(sub, a->src);
  sub.add_option("--t", a->steps, "comma-separated steps (default: 10 evenly spaced over [0, T))");
  sub.add_option("--json", a->json, "write the per-t metrics here");
  sub.add_option("--split", a->split, "val (the held-out places) or eval")->capture_default_str();
  return [a] {
    install_stop_handlers();  // a signal stops it between units of work: exit 128+N, what is done kept
    LoadedModel m = load_model_source(a->src);
    auto data = dataset_of(m.config.config);
    const auto& sets = sets_of_split(*data, a->split);
    DatasetEvalOptions o = m.config.config.eval;
    const std::vector<int64_t> steps = parse_steps(a->steps, m.model->noise->options().num_train_timesteps);
    std::vector<SetDescriptors> first;
    nlohmann::json j = nlohmann::json::array();
    std::string table = "| t | D->S R@1 | D->S AP | S->D R@1 | S->D AP |\n|---:|---:|---:|---:|---:|\n";
    int64_t best = -1;
    double best_r1 = -1, best_ap = -1;
    for (int64_t t : steps) {
      o.descriptors.t_star = t;
      auto descs = extract_sets(m.model, *data, sets, o, first.empty() ? nullptr : &first);
      if (first.empty()) first = descs;
      const DatasetEvalResult r = score_sets(std::move(descs), o);
      // Mean over the sets (SUES-200's altitudes) of each direction.
      double d_r1 = 0, d_ap = 0, s_r1 = 0, s_ap = 0;
      int n = 0;
      for (const auto& row : r.rows) {
        const bool ds = row.direction == "drone->satellite";
        (ds ? d_r1 : s_r1) += row.report.metrics.r1;
        (ds ? d_ap : s_ap) += row.report.metrics.ap;
        n += ds;
      }
      d_r1 /= n, d_ap /= n, s_r1 /= n, s_ap /= n;
      table += fmt::format("| {} | {:.2f} | {:.2f} | {:.2f} | {:.2f} |\n", t, d_r1, d_ap, s_r1, s_ap);
      j.push_back({{"t", t},
                   {"drone_to_satellite", {{"R@1", d_r1}, {"AP", d_ap}}},
                   {"satellite_to_drone", {{"R@1", s_r1}, {"AP", s_ap}}}});
      if (d_r1 > best_r1 || (d_r1 == best_r1 && d_ap > best_ap)) best = t, best_r1 = d_r1, best_ap = d_ap;
    }
    fmt::print("{}\nbest t* = {} (drone -> satellite R@1 {:.2f}, AP {:.2f}): set model.noise.t_star={}\n", table, best,
               best_r1, best_ap, best);
    if (!a->json.empty()) write_file_atomic(a->json, nlohmann::json{{"steps", j}, {"best_t", best}}.dump(2) + "\n");
    return 0;
  };
}

const CommandSetup kSelectTSetup("select-t", setup_select_t, Reach::TorchOnly);

}  // namespace dul::apps
