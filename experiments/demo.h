// `dul demo`: the method end to end on the embedded synthetic world, resumable stage by stage:
//   world    dul synth --preset demo (University-1652 layout, appearance shift between views)
//   priors   the config's prior sources for every UAV image
//   prompts  stage 1 through the layered rasterizer, in the benchmarks' condition by default:
//            the world's known cameras as a reconstruction gives them (a frame of their own,
//            COLMAP's camera errors; docs/stage1.md), or COLMAP on each place's views rendered
//            again at --colmap-view-size (--colmap; the perspective fallback takes over where it
//            fails); also the world's own frame (an upper bound) and the flight-log heading, two
//            conditions reported beside it; stage1.md lists the path and frame of every place
//   train    the tiny model (configs/demo/train.yaml), then the contrastive baseline
//            (configs/demo/contrastive.yaml)
//   eval     both directions on the test split, the trained model beside the baselines (stage
//            1's prompt alone at the best of its turns, the prompt encoder alone, the untrained
//            model, the UAV image, the contrastive model), results.md/json and the visual report
#pragma once

#include <string>
#include <vector>

namespace dul {

struct DemoOptions {
  std::string out = "runs/demo";
  std::string config = "builtin:configs/demo/train.yaml";
  std::string synth = "builtin:configs/synth/demo.yaml";
  std::string contrastive_config = "builtin:configs/demo/contrastive.yaml";  // the field's standard baseline
  std::vector<std::string> overrides;  // on the training config (after the demo's own)
  bool colmap = false;
  int colmap_view_size = 384;  // px of the views COLMAP reconstructs from (the model keeps the world's)
  int jobs = 0;                // 0: every core
};

struct DemoOutcome {
  std::string table;  // markdown, every method
  bool beats_baselines = false;
  double margin_d2s = 0, margin_s2d = 0;  // R@1 points over the best baseline, per direction
  int signal = 0;                         // training was stopped by this signal (nothing evaluated; a rerun resumes)
};

DemoOutcome run_demo(const DemoOptions& o);

}  // namespace dul
