// `dul demo`: the method end to end on the embedded synthetic world, resumable stage by stage:
//   world    dul synth --preset demo (University-1652 layout, appearance shift between views)
//   priors   the config's prior sources for every UAV image
//   prompts  stage 1 through the layered rasterizer: from the world's known poses and depth by
//            default, or COLMAP on each place's views rendered again at --colmap-view-size
//            (--colmap; the perspective fallback takes over where it fails); stage1.md lists the
//            path every place took
//   train    the tiny model (configs/demo/train.yaml)
//   eval     both directions on the test split, the trained model beside the baselines (stage
//            1's prompt alone, the prompt encoder alone, the untrained model, the UAV image),
//            results.md/json and the visual report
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
  int jobs = 0;  // 0: every core
};

struct DemoOutcome {
  std::string table;        // markdown, every method
  bool beats_baselines = false;
  double margin_d2s = 0, margin_s2d = 0;  // R@1 points over the best baseline, per direction
  int signal = 0;  // training was stopped by this signal (nothing evaluated; a rerun resumes)
};

DemoOutcome run_demo(const DemoOptions& o);

}  // namespace dul
