// The paper's configs resolve to the paper's settings (configs/paper.yaml, docs/paper-fidelity.md),
// and dul_improvements.yaml to dul's, so `dul config` of either shows what it runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "core/config/node.h"
#include "core/error.h"
#include "experiments/experiment_config.h"
#include "tests/test_util.h"

namespace dul {
namespace {

namespace fs = std::filesystem;

// The scalar at a dotted path of the resolved tree, or its items joined by ", " for a list.
std::string at(const ConfigNode& root, const std::string& dotted) {
  const ConfigNode* n = &root;
  size_t start = 0;
  while (n && start <= dotted.size()) {
    const size_t dot = dotted.find('.', start);
    n = n->find(dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  if (!n) return "(missing)";
  if (!n->is_sequence()) return n->text();
  std::string out;
  for (const auto& item : n->items()) out += (out.empty() ? "" : ", ") + item.text();
  return out;
}

std::vector<std::string> paper_configs() {
  std::vector<std::string> files;
  for (const char* dir : {"configs/university1652", "configs/sues200"})
    for (const auto& e : fs::directory_iterator(test::source_path(dir)))
      if (e.path().extension() == ".yaml" && e.path().stem() != "dul_improvements") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(PaperConfigs, ResolveToThePapersSettings) {
  const auto files = paper_configs();
  ASSERT_GE(files.size(), 9u);  // 5 University-1652, 4 SUES-200
  for (const auto& f : files) {
    SCOPED_TRACE(f);
    const ConfigNode r = resolve_experiment(f, {}).resolved();
    // Eq. 19: uncertainty over the three image-space terms (the two left without the wavelet
    // loss, Table III); the latent term at a fixed weight.
    const bool no_wavelet = f.find("no_wavelet") != std::string::npos;
    EXPECT_EQ(at(r, "losses.uncertainty.terms"), no_wavelet ? "perceptual, mask" : "perceptual, swt, mask");
    EXPECT_EQ(at(r, "losses.latent.kind"), "mse");
    EXPECT_EQ(at(r, "losses.latent.weight"), "1");
    EXPECT_EQ(at(r, "render.finish.strength"), "0.5");  // "mild" harmonisation
    EXPECT_EQ(at(r, "render.finish.crop_fraction"), "0.2");
    EXPECT_EQ(at(r, "render.finish.inpaint"), "torchscript");  // Sec. III-A: LaMa (r71)
    if (at(r, "render.type") == "ortho_layered") {
      EXPECT_EQ(at(r, "render.center"), "bbox");             // Eq. 3: the bounding box's origin
      EXPECT_EQ(at(r, "render.plane.up_from"), "heights");   // after Eq. 2
      EXPECT_EQ(at(r, "render.plane.lower_fraction"), "1");  // Eq. 1: RANSAC on the point set
      EXPECT_EQ(at(r, "render.colmap.dense"), "on");         // "sparse and dense reconstructions"
      EXPECT_EQ(at(r, "render.raster.ground_band_m"), "0.12");
      EXPECT_EQ(at(r, "render.ground_band_sigmas"), "0");  // b as given, not widened
      EXPECT_EQ(at(r, "render.ground_fill"), "false");     // holes go to the inpainter alone
    }
    EXPECT_EQ(at(r, "model.cond_encoder.presence_planes"), "false");
    // Sec. III-C: a frozen ControlNet checkpoint (its trained hint embedding takes C), its outputs read.
    EXPECT_EQ(at(r, "model.controlnet.features"), "residuals");
    EXPECT_EQ(at(r, "model.controlnet.trainable"), "false");
    EXPECT_NE(at(r, "model.controlnet.weights"), "");  // Eq. 9-10: g_theta reads M's 3 channels
    const bool text = f.find("text_prompt") != std::string::npos;
    if (!text) {
      EXPECT_EQ(at(r, "model.projector.kind"), "mlp");  // Eq. 7: tokens from the global feature
      EXPECT_EQ(at(r, "model.projector.tokens"), "77");
    }
    if (!no_wavelet) EXPECT_EQ(at(r, "losses.swt.level_weights"), "1, 0.5, 0.1");  // Eq. 17: levels 1-2 emphasised
  }
}

// A term switched off but still weighed by Eq. 19 is refused when the config resolves (dul
// config), naming the file and line, not only when a run builds its losses.
TEST(PaperConfigs, AnUncertaintyTermThatIsSwitchedOffIsAnErrorNamingFileAndLine) {
  const std::string full = test::source_path("configs/university1652/full.yaml");
  try {
    resolve_experiment(full, {"losses.swt=none"});
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("paper.yaml:"), std::string::npos) << m;  // where the terms are written
    EXPECT_NE(m.find("losses.uncertainty.terms: 'swt'"), std::string::npos) << m;
  }
}

TEST(PaperConfigs, DulImprovementsUndoEachDeparture) {
  const ConfigNode r =
      resolve_experiment(test::source_path("configs/university1652/dul_improvements.yaml"), {}).resolved();
  EXPECT_EQ(at(r, "model.projector.kind"), "query");
  EXPECT_EQ(at(r, "losses.latent.kind"), "infonce");
  EXPECT_EQ(at(r, "losses.uncertainty.terms"), "");
  EXPECT_EQ(at(r, "losses.swt.level_weights"), "");
  EXPECT_EQ(at(r, "render.finish.strength"), "1");
  EXPECT_EQ(at(r, "render.ground_band_sigmas"), "2");
  EXPECT_EQ(at(r, "render.ground_fill"), "true");
  EXPECT_EQ(at(r, "model.cond_encoder.presence_planes"), "true");
  EXPECT_EQ(at(r, "model.controlnet.features"), "hidden");
  EXPECT_EQ(at(r, "render.center"), "auto");
  EXPECT_EQ(at(r, "render.plane.up_from"), "cameras");
  EXPECT_EQ(at(r, "render.plane.lower_fraction"), "0.5");
}

}  // namespace
}  // namespace dul
