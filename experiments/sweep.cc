#include "experiments/sweep.h"

#include <filesystem>
#include <fstream>
#include <functional>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/config/loader.h"
#include "core/config/yaml_io.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/registry/build_context.h"
#include "core/runtime/log.h"
#include "core/train/signals.h"
#include "experiments/experiment_config.h"
#include "experiments/inference.h"
#include "experiments/synthetic_data.h"
#include "experiments/trainer.h"
#include "retrieval/dataset_eval.h"

namespace fs = std::filesystem;

namespace dul {

void SweepOptions::validate() const {
  require(!name.empty(), "name", "must be set");
  require(!variants.empty(), "variants", "must list at least one variant");
  std::set<std::string> seen;
  for (const auto& v : variants) {
    require(!v.name.empty() && v.name.find('/') == std::string::npos, "variants", "each needs a name without '/'");
    require(seen.insert(v.name).second, "variants", "'{}' appears twice", v.name);
    require(!v.config.empty() || !config.empty(), "config", "variant '{}' has no config and the sweep names none",
            v.name);
  }
}

namespace {

// A path of the sweep file, as _base_ paths are: relative to the file's folder, or builtin:.
std::string relative_to(const std::string& file, const std::string& p) {
  if (p.rfind("builtin:", 0) == 0 || fs::path(p).is_absolute()) return p;
  if (file.rfind("builtin:", 0) == 0) return (fs::path(file).parent_path() / p).lexically_normal().string();
  return (fs::absolute(file).parent_path() / p).lexically_normal().string();
}

// A short name of a config section (a dotted path, e.g. data.transform): variants with equal
// sections share the data made from it.
std::string section_hash(const ConfigNode& resolved, const std::string& path) {
  const ConfigNode* n = &resolved;
  for (size_t start = 0; n && start <= path.size();) {
    const size_t dot = std::min(path.find('.', start), path.size());
    n = n->find(path.substr(start, dot - start));
    start = dot + 1;
  }
  return fmt::format("{:08x}", std::hash<std::string>{}(n ? emit_yaml(*n) : "") & 0xffffffffu);
}

struct Finished {
  std::string name, note;
  DatasetEvalResult result;
  nlohmann::json json;
};

// The rows of a result, and back (the table of a rerun reads the finished variants' files).
nlohmann::json rows_json(const DatasetEvalResult& r) {
  nlohmann::json j;
  j["protocol"] = r.metric;
  for (const auto& row : r.rows) {
    const auto& m = row.report.metrics;
    j["rows"].push_back({{"set", row.set},
                         {"direction", row.direction},
                         {"R@1", m.r1},
                         {"R@5", m.r5},
                         {"R@10", m.r10},
                         {"R@top1", m.r_top1},
                         {"AP", m.ap}});
  }
  return j;
}

DatasetEvalResult result_of(const nlohmann::json& j) {
  DatasetEvalResult r;
  r.metric = j.at("protocol").get<std::string>();
  for (const auto& row : j.at("rows")) {
    DirectionResult d;
    d.set = row.at("set").get<std::string>();
    d.direction = row.at("direction").get<std::string>();
    auto& m = d.report.metrics;
    m.r1 = row.at("R@1").get<double>();
    m.r5 = row.at("R@5").get<double>();
    m.r10 = row.at("R@10").get<double>();
    m.r_top1 = row.at("R@top1").get<double>();
    m.ap = row.at("AP").get<double>();
    r.rows.push_back(std::move(d));
  }
  return r;
}

std::string csv(const std::vector<Finished>& done) {
  std::string out = "variant,set,direction,R@1,R@5,R@10,AP\n";
  for (const auto& f : done)
    for (const auto& row : f.result.rows) {
      const auto& m = row.report.metrics;
      out += fmt::format("{},{},{},{:.4f},{:.4f},{:.4f},{:.4f}\n", f.name, row.set, row.direction, m.r1, m.r5, m.r10,
                         m.ap);
    }
  return out;
}

// One bar per variant (per set when there are several), labelled with its value.
void bar_chart(const std::string& path, const std::vector<Finished>& done, const std::string& metric,
               const std::string& title) {
  std::vector<std::pair<std::string, double>> bars;
  for (const auto& f : done)
    for (const auto& [k, v] : f.result.flat()) {
      if (k.size() < metric.size() || k.compare(k.size() - metric.size(), metric.size(), metric) != 0) continue;
      const std::string set = k.substr(0, k.size() - metric.size());
      bars.emplace_back(f.name + (set.empty() ? "" : " " + set.substr(0, set.size() - 1)), v);
    }
  const int bar_w = 70, gap = 30, left = 60, top = 50, plot_h = 300, bottom = 150;
  const int w = std::max(480, left + static_cast<int>(bars.size()) * (bar_w + gap) + gap);
  cv::Mat img(top + plot_h + bottom, w, CV_8UC3, cv::Scalar(255, 255, 255));
  double vmax = 1;
  for (const auto& b : bars) vmax = std::max(vmax, b.second);
  vmax = std::ceil(vmax / 10.0) * 10.0;
  cv::putText(img, title + ": " + metric + " (%)", {10, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
  for (int g = 0; g <= 4; ++g) {
    const int y = top + plot_h - g * plot_h / 4;
    cv::line(img, {left, y}, {w - 10, y}, {220, 220, 220}, 1);
    cv::putText(img, fmt::format("{:g}", vmax * g / 4), {10, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {80, 80, 80}, 1,
                cv::LINE_AA);
  }
  for (size_t i = 0; i < bars.size(); ++i) {
    const int x = left + gap + static_cast<int>(i) * (bar_w + gap);
    const int h = static_cast<int>(plot_h * bars[i].second / vmax);
    cv::rectangle(img, {x, top + plot_h - h}, {x + bar_w, top + plot_h},
                  i == 0 ? cv::Scalar(180, 110, 40) : cv::Scalar(200, 170, 120), cv::FILLED);
    cv::putText(img, fmt::format("{:.1f}", bars[i].second), {x + 8, top + plot_h - h - 6}, cv::FONT_HERSHEY_SIMPLEX,
                0.5, {0, 0, 0}, 1, cv::LINE_AA);
    // Names run downwards at an angle: a rotated text block.
    cv::Mat label(24, 150, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(label, bars[i].first.substr(0, 22), {2, 17}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    cv::Mat rot;
    cv::rotate(label, rot, cv::ROTATE_90_CLOCKWISE);
    const int lx = x + bar_w / 2 - 12, ly = top + plot_h + 6;
    const cv::Rect roi(lx, ly, rot.cols, std::min(rot.rows, img.rows - ly));
    rot(cv::Rect(0, 0, roi.width, roi.height)).copyTo(img(roi));
  }
  fs::create_directories(fs::path(path).parent_path());
  if (!cv::imwrite(path, img)) throw Error(path + ": could not write the chart");
}

}  // namespace

int run_sweep(const std::string& sweep_file, const SweepRunOptions& ro) {
  const SweepOptions s = parse_options<SweepOptions>(load_config(sweep_file), "");
  for (const auto& name : ro.only) {
    bool known = false;
    for (const auto& v : s.variants) known = known || v.name == name;
    if (!known) throw ConfigError(sweep_file + ": no variant named '" + name + "'");
  }
  const fs::path out = fs::absolute(ro.out.empty() ? (fs::path(s.output_dir) / s.name) : fs::path(ro.out));
  fs::create_directories(out);
  const fs::path data = out / "data";

  std::vector<Finished> done;
  for (const SweepVariant& v : s.variants) {
    const fs::path dir = out / "variants" / v.name;
    const fs::path metrics = dir / "metrics.json";  // written last: the variant is finished
    const bool selected = ro.only.empty() || std::find(ro.only.begin(), ro.only.end(), v.name) != ro.only.end();
    if (!fs::exists(metrics) && selected) {
      spdlog::info("sweep {}: variant {} ({})", s.name, v.name, v.note.empty() ? "as configured" : v.note);
      const std::string config = relative_to(sweep_file, v.config.empty() ? s.config : v.config);
      std::vector<std::string> ov = s.overrides;
      ov.insert(ov.end(), v.overrides.begin(), v.overrides.end());
      ov.insert(ov.end(), ro.overrides.begin(), ro.overrides.end());
      ov.push_back("run.name=" + v.name);
      ov.push_back("run.output_dir=" + (dir / "runs").string());
      if (!s.synthetic_world.empty()) {
        // Data keyed by the sections it depends on: a variant with its own render: section (the
        // perspective-only ablation) gets its own prompts, the others share them.
        const ResolvedConfig probe = resolve_experiment(config, ov);
        const ConfigNode resolved = probe.resolved();
        const std::string priors = (data / ("priors-" + section_hash(resolved, "priors"))).string();
        ov.push_back("data.root=" + (data / "world").string());
        ov.push_back("data.priors_root=" + priors);
        ov.push_back(
            "data.prompts_root=" +
            (data / ("prompts-" + section_hash(resolved, "render") + "-" + section_hash(resolved, "priors"))).string());
      }
      ResolvedConfig rc = resolve_experiment(config, ov);
      if (!s.synthetic_world.empty()) {
        SyntheticDataOptions so;
        so.synth = relative_to(sweep_file, s.synthetic_world);
        so.jobs = ro.jobs;
        prepare_synthetic_data(rc.config, so);
        // The VAE stand-in, shared by the variants that train it alike (on images of one size).
        const std::string vae_dir = (data / ("vae-" + section_hash(rc.resolved(), "vae_pretrain") + "-" +
                                             section_hash(rc.resolved(), "data.transform")))
                                        .string();
        const std::vector<std::string> vae = synthetic_vae_overrides(rc.config, vae_dir);
        if (!vae.empty()) {
          ov.insert(ov.end(), vae.begin(), vae.end());
          rc = resolve_experiment(config, ov);
        }
        // It learns from the prompts too: keyed by what makes them as well.
        const ConfigNode res = rc.resolved();
        const std::string enc_dir =
            (data / ("prompt_encoder-" + section_hash(res, "prompt_encoder_pretrain") + "-" +
                     section_hash(res, "vae_pretrain") + "-" + section_hash(res, "data.transform") + "-" +
                     section_hash(res, "render") + "-" + section_hash(res, "priors")))
                .string();
        const std::vector<std::string> enc = synthetic_prompt_encoder_overrides(rc.config, enc_dir);
        if (!enc.empty()) {
          ov.insert(ov.end(), enc.begin(), enc.end());
          rc = resolve_experiment(config, ov);
        }
      }
      TrainInvocation inv;
      inv.config_path = config;
      inv.overrides = ov;
      inv.command_line = "dul sweep " + sweep_file + " (variant " + v.name + ")";
      inv.resume = "auto";
      const TrainResult tr = run_training(rc, inv);
      if (!tr.completed)
        throw Stopped(tr.signal, "sweep " + s.name + ": stopped by signal " + std::to_string(tr.signal) +
                                     " during variant " + v.name +
                                     " after its checkpoint; run the sweep again to resume it");
      throw_if_stopped("sweep " + s.name);
      DiffusionUavLoc model = load_trained_model(rc.config, tr.run_dir);
      BuildContext ctx;
      auto ds = build_component<DatasetFamily>(rc.config.data, ctx);
      const DatasetEvalResult r = evaluate_model(model, *ds, rc.config.eval);
      nlohmann::json j = rows_json(r);
      j["variant"] = v.name;
      j["note"] = v.note;
      j["run"] = tr.run_dir;
      j["metrics"] = r.flat();
      write_file_atomic((dir / "metrics.md").string(), r.markdown(v.name));
      write_file_atomic(metrics.string(), j.dump(2) + "\n");
    } else if (fs::exists(metrics) && selected) {
      spdlog::info("sweep {}: variant {} is finished, skipped", s.name, v.name);
    }
    if (!fs::exists(metrics)) continue;
    std::ifstream in(metrics);
    nlohmann::json j;
    in >> j;
    done.push_back({v.name, v.note, result_of(j), j});
  }

  std::vector<std::pair<std::string, const DatasetEvalResult*>> rows;
  rows.reserve(done.size());
  for (const auto& f : done) rows.emplace_back(f.name, &f.result);
  std::string md =
      "# " + s.name + "\n\n" + (rows.empty() ? std::string("no finished variants\n") : markdown_table(rows));
  md += "\n| Variant | Change |\n|---|---|\n";
  for (const auto& f : done) md += "| " + f.name + " | " + (f.note.empty() ? "-" : f.note) + " |\n";
  write_file_atomic((out / "results.md").string(), md);
  write_file_atomic((out / "results.csv").string(), csv(done));
  if (!done.empty()) bar_chart((out / "chart.png").string(), done, s.chart, s.name);
  fmt::print("{}\n", md);
  fmt::print("{} of {} variants finished; results in {}/results.md, .csv, chart.png\n", done.size(), s.variants.size(),
             out.string());
  return static_cast<int>(done.size());
}

}  // namespace dul
