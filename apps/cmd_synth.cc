// dul synth --preset tiny|demo --format university1652|sues200 --out DIR [flags] [key=value ...]
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apps/cmd_synth.h"
#include "core/config/loader.h"
#include "core/runtime/log.h"
#include "core/train/signals.h"
#include "datasets/synthetic/world.h"

namespace dul::apps {

Runner setup_synth(CLI::App& sub) {
  struct Args {
    std::string preset = "tiny", config, format, out;
    std::vector<std::string> overrides;
    int train = -1, test = -1, distractors = -1, scenes = -1, views = -1, size = -1, sat_size = -1, jobs = -1;
    int64_t seed = -1;
    std::vector<double> altitudes;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("--preset", a->preset, "tiny (seconds; tests) or demo (the demo's world)")->capture_default_str();
  sub.add_option("--config", a->config, "a YAML file of synth options instead of a preset");
  sub.add_option("--format", a->format, "university1652 or sues200 (default: the preset's)");
  sub.add_option("--out", a->out, "output folder")->required();
  sub.add_option("--train-places", a->train, "University-1652: training places");
  sub.add_option("--test-places", a->test, "University-1652: test places with queries");
  sub.add_option("--distractors", a->distractors, "University-1652: gallery-only places");
  sub.add_option("--scenes", a->scenes, "SUES-200: scenes");
  sub.add_option("--views", a->views, "views per orbit (azimuth steps)");
  sub.add_option("--altitudes", a->altitudes,
                 "University-1652: orbit altitudes in metres (one pitch each via pitches_deg=...)");
  sub.add_option("--size", a->size, "drone image size (px)");
  sub.add_option("--sat-size", a->sat_size, "satellite image size (px)");
  sub.add_option("--seed", a->seed, "world seed");
  sub.add_option("--jobs", a->jobs, "worker threads (0: every core)");
  sub.add_option("overrides", a->overrides, "option overrides, e.g. scene.cell_m=0.5 appearance.season=0.5");
  return [a] {
    install_stop_handlers();  // a signal stops it between units of work: exit 128+N, what is done kept
    const std::string source = a->config.empty() ? "builtin:configs/synth/" + a->preset + ".yaml" : a->config;
    ConfigNode node = load_config(source);
    std::vector<std::string> ov = a->overrides;
    auto flag = [&](const char* key, auto value, bool set) {
      if (set) ov.push_back(fmt::format("{}={}", key, value));
    };
    flag("format", a->format, !a->format.empty());
    flag("train_places", a->train, a->train >= 0);
    flag("test_places", a->test, a->test >= 0);
    flag("distractor_places", a->distractors, a->distractors >= 0);
    flag("scenes", a->scenes, a->scenes >= 0);
    flag("azimuth_steps", a->views, a->views >= 0);
    flag("drone_size", a->size, a->size >= 0);
    flag("satellite_size", a->sat_size, a->sat_size >= 0);
    flag("seed", a->seed, a->seed >= 0);
    flag("jobs", a->jobs, a->jobs >= 0);
    if (!a->altitudes.empty()) ov.push_back(fmt::format("altitudes_m=[{}]", fmt::join(a->altitudes, ", ")));
    apply_overrides(node, ov);
    synth::SynthOptions opts = parse_options<synth::SynthOptions>(node, "");
    spdlog::info("synth: {} world, seed {}, into {}", opts.format, opts.seed, a->out);
    const synth::SynthSummary s = synth::write_world(opts, a->out);
    fmt::print("wrote {} places, {} drone images, {} satellite images to {} in {:.1f} s\n", s.places, s.drone_images,
               s.satellite_images, a->out, s.seconds);
    return 0;
  };
}

const CommandSetup kSynthSetup("synth", setup_synth, Reach::TorchOnly);

}  // namespace dul::apps
