#include "retrieval/dataset_eval.h"
#include "retrieval/metric_family.h"

#include <algorithm>
#include <cctype>
#include <map>

#include <fmt/format.h>
#include <torch/torch.h>

#include "core/error.h"
#include "core/io/file_identity.h"
#include "core/runtime/log.h"

namespace dul {

namespace {

template <class Item>
std::vector<size_t> rows_of(const std::vector<Item>& items, std::map<std::string, size_t>& index,
                            std::vector<Item>& distinct) {
  std::vector<size_t> rows;
  for (const auto& it : items) {
    auto [pos, added] = index.emplace(it.image, distinct.size());
    if (added) distinct.push_back(it);
    rows.push_back(pos->second);
  }
  return rows;
}

std::vector<DroneItem> subset(const std::vector<DroneItem>& q, int64_t max) {
  if (max <= 0 || static_cast<int64_t>(q.size()) <= max) return q;
  std::vector<DroneItem> out;
  for (int64_t k = 0; k < max; ++k) out.push_back(q[static_cast<size_t>(k * static_cast<int64_t>(q.size()) / max)]);
  return out;
}

// What a descriptor depends on: the bytes of every file it reads, the place, the prompt. The query
// noise is one fixed tensor (DiffusionUavLocImpl::predict_latent), so two items with equal keys
// get the same descriptor.
std::string identity(const DroneItem& it) {
  std::string k = file_content_key(it.image) + "|" + std::to_string(it.label) + "|" + it.prompt + "|" + it.text_key;
  for (const std::string& p : it.priors) k += "|" + (p.empty() ? std::string() : file_content_key(p));
  return k;
}
std::string identity(const SatelliteItem& it) { return file_content_key(it.image) + "|" + std::to_string(it.label); }
// A prompt-only describer's (Describer::drone_reads_prompt_only): the prompt and the place.
std::string prompt_identity(const DroneItem& it) {
  return it.prompt + "|" + it.text_key + "|" + std::to_string(it.label);
}
std::string prompt_identity(const SatelliteItem& it) { return identity(it); }

// Describes each distinct content once and gives every item its row: a layout may list one
// image under two folders (the demo world links query_drone's images to gallery_drone's).
template <class Item, class Describe>
DescriptorSet describe_once(const std::vector<Item>& items, Describe describe, bool prompt_only = false) {
  std::map<std::string, int64_t> first;
  std::vector<Item> distinct;
  std::vector<int64_t> row;
  for (const Item& it : items) {
    const auto [pos, added] =
        first.emplace(prompt_only ? prompt_identity(it) : identity(it), static_cast<int64_t>(distinct.size()));
    if (added) distinct.push_back(it);
    row.push_back(pos->second);
  }
  DescriptorSet d = describe(distinct);
  if (distinct.size() == items.size()) return d;
  DescriptorSet out;
  out.variants = d.variants;
  out.descriptors = d.descriptors.index_select(0, d.rows_of(row));
  for (const Item& it : items) {
    out.labels.push_back(it.label);
    out.paths.push_back(it.image);
  }
  return out;
}

EvalReport score(const RetrievalMetric& metric, const std::string& name, const DescriptorSet& qs,
                 const std::vector<size_t>& qr, const DescriptorSet& gs, const std::vector<size_t>& gr) {
  const DescriptorSet q = pick_rows(qs, qr), g = pick_rows(gs, gr);
  EvalReport r;
  if (q.variants > 1 || g.variants > 1) {
    if (!metric.pools_variants())  // build_metric refuses it up front; a caller that did not gets this
      throw ConfigError("eval.metric '" + name + "' scores one descriptor per item; these items have " +
                        std::to_string(std::max(q.variants, g.variants)) + " (eval.descriptors.satellite_turns)");
    r = metric.evaluate_pooled(q.descriptors, q.variants, q.labels, g.descriptors, g.variants, g.labels);
  } else {
    r = metric.evaluate(q.descriptors, q.labels, g.descriptors, g.labels);
  }
  r.metrics.protocol = name;  // a report names the plugin that scored it
  return r;
}

}  // namespace

DescriptorSet pick_rows(const DescriptorSet& s, const std::vector<size_t>& rows) {
  DescriptorSet out;
  out.variants = s.variants;
  std::vector<int64_t> idx(rows.begin(), rows.end());
  for (size_t r : rows) {
    out.labels.push_back(s.labels[r]);
    out.paths.push_back(s.paths[r]);
  }
  out.descriptors = s.descriptors.index_select(0, s.rows_of(idx));
  return out;
}

DatasetEvalResult score_sets(std::vector<SetDescriptors> sets, const DatasetEvalOptions& o) {
  DatasetEvalResult r;
  r.metric = o.metric.type;
  const std::shared_ptr<RetrievalMetric> metric = build_metric(o);
  for (const auto& s : sets) {
    r.rows.push_back({s.name, "drone->satellite",
                      score(*metric, r.metric, s.drone, s.query_drone, s.satellite, s.gallery_satellite)});
    r.rows.push_back({s.name, "satellite->drone",
                      score(*metric, r.metric, s.satellite, s.query_satellite, s.drone, s.gallery_drone)});
  }
  r.sets = std::move(sets);
  return r;
}

DatasetEvalResult evaluate_model(DiffusionUavLoc& model, CrossViewDataset& data, const DatasetEvalOptions& o) {
  return evaluate_model(model, data, data.eval_sets(), o);
}

std::vector<SetDescriptors> extract_sets(DiffusionUavLoc& model, CrossViewDataset& data,
                                         const std::vector<EvalSet>& eval_sets, const DatasetEvalOptions& o,
                                         const std::vector<SetDescriptors>* reuse) {
  ModelDescriber d(model, o.descriptors);
  return extract_sets(d, data, eval_sets, o, reuse);
}

std::vector<SetDescriptors> extract_sets(Describer& describer, CrossViewDataset& data,
                                         const std::vector<EvalSet>& eval_sets, const DatasetEvalOptions& o,
                                         const std::vector<SetDescriptors>* reuse) {
  build_metric(o);  // a metric that cannot score these descriptors fails now, not after them
  const SampleReader reader(data.options().transform, BadSamplePolicy::Error, nullptr, describer.needs_prompt(),
                            data.text_prompts());
  std::vector<SetDescriptors> sets;
  for (size_t k = 0; k < eval_sets.size(); ++k) {
    const EvalSet& es = eval_sets[k];
    SetDescriptors s;
    s.name = es.name;
    std::map<std::string, size_t> di, si;
    std::vector<DroneItem> drones;
    std::vector<SatelliteItem> sats;
    s.query_drone = rows_of(subset(es.query_drone, o.max_queries), di, drones);
    s.gallery_drone = rows_of(es.gallery_drone, di, drones);
    s.query_satellite = rows_of(es.query_satellite, si, sats);
    s.gallery_satellite = rows_of(es.gallery_satellite, si, sats);
    const std::string tag = es.name.empty() ? "" : es.name + ": ";
    s.drone = describe_once(
        drones,
        [&](const std::vector<DroneItem>& d) {
          return drone_descriptors(describer, reader, d, o.descriptors, tag + "drone descriptors");
        },
        describer.drone_reads_prompt_only());
    s.satellite = reuse ? reuse->at(k).satellite : describe_once(sats, [&](const std::vector<SatelliteItem>& d) {
      return satellite_descriptors(describer, reader, d, o.descriptors, tag + "satellite descriptors");
    });
    sets.push_back(std::move(s));
  }
  return sets;
}

DatasetEvalResult evaluate_model(DiffusionUavLoc& model, CrossViewDataset& data, const std::vector<EvalSet>& eval_sets,
                                 const DatasetEvalOptions& o) {
  return score_sets(extract_sets(model, data, eval_sets, o), o);
}

std::map<std::string, double> DatasetEvalResult::flat(const std::string& prefix) const {
  std::map<std::string, double> m;
  for (const auto& row : rows) {
    const std::string k = prefix + (row.set.empty() ? "" : row.set + "/") + row.direction + "/";
    const auto& x = row.report.metrics;
    m[k + "R@1"] = x.r1;
    m[k + "R@5"] = x.r5;
    m[k + "R@10"] = x.r10;
    m[k + "R@top1"] = x.r_top1;
    m[k + "AP"] = x.ap;
  }
  return m;
}

nlohmann::json DatasetEvalResult::json() const {
  nlohmann::json j;
  j["protocol"] = metric;
  for (const auto& row : rows) {
    nlohmann::json r = report_json(row.report);
    if (!row.set.empty()) r["altitude"] = row.set;
    j["results"].push_back({{"set", row.set}, {"direction", row.direction}, {"metrics", r}});
  }
  // The first set's numbers at the top level, as eval-descriptors writes them.
  for (const auto& row : rows) {
    if (row.set != rows.front().set) continue;
    const std::string d = row.direction == "drone->satellite" ? "drone_to_satellite" : "satellite_to_drone";
    j[d] = {{"R@1", row.report.metrics.r1},
            {"R@5", row.report.metrics.r5},
            {"R@10", row.report.metrics.r10},
            {"R@top1", row.report.metrics.r_top1},
            {"AP", row.report.metrics.ap}};
  }
  return j;
}

std::string markdown_table(const std::vector<std::pair<std::string, const DatasetEvalResult*>>& methods) {
  // The paper's column order: drone -> satellite R@1, AP, then satellite -> drone R@1, AP.
  if (methods.empty()) return "";
  const bool sets_named = !methods.front().second->rows.empty() && !methods.front().second->rows.front().set.empty();
  std::string s = fmt::format("Protocol: {}\n\n", methods.front().second->metric);
  s += sets_named ? "| Method | Set |" : "| Method |";
  s += " D->S R@1 | D->S AP | S->D R@1 | S->D AP | D->S R@5 | D->S R@10 | D->S R@top1 | S->D R@5 | S->D R@10 | S->D "
       "R@top1 |\n";
  s += sets_named ? "|---|---|" : "|---|";
  s += "---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& [method, r] : methods) {
    std::map<std::string, std::map<std::string, const RetrievalMetrics*>> by_set;
    std::vector<std::string> order;
    for (const auto& row : r->rows) {
      if (!by_set.count(row.set)) order.push_back(row.set);
      by_set[row.set][row.direction] = &row.report.metrics;
    }
    for (const auto& set : order) {
      const RetrievalMetrics* d = by_set[set]["drone->satellite"];
      const RetrievalMetrics* a = by_set[set]["satellite->drone"];
      if (!d || !a) continue;
      const bool altitude = !set.empty() && std::all_of(set.begin(), set.end(), ::isdigit);
      s += sets_named ? fmt::format("| {} | {}{} |", method, set, altitude ? " m" : "") : fmt::format("| {} |", method);
      s += fmt::format(" {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} |\n",
                       d->r1, d->ap, a->r1, a->ap, d->r5, d->r10, d->r_top1, a->r5, a->r10, a->r_top1);
    }
  }
  return s;
}

}  // namespace dul
