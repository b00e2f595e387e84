// The renderer plugins: ortho_layered (the full stage-1 pipeline, with the fallback) and
// perspective (the fallback alone, e.g. for the perspective-only ablation).
#include "geometry/ortho_pipeline.h"

namespace dul {
namespace {

class OrthoLayered final : public Renderer {
 public:
  explicit OrthoLayered(OrthoOptions o) : o_(std::move(o)) {}
  RenderResult render(const RenderInput& in) override { return render_ortho(in, o_); }

 private:
  OrthoOptions o_;
};

class Perspective final : public Renderer {
 public:
  explicit Perspective(PerspectiveOptions o) : o_(std::move(o)) {}
  RenderResult render(const RenderInput& in) override {
    return render_perspective(in, o_.fallback, o_.finish, "the perspective renderer was selected");
  }

 private:
  PerspectiveOptions o_;
};

const Registration<RendererFamily, OrthoOptions> kOrtho(
    "ortho_layered", "reconstruction, ground plane, layered rasterisation and finishing (falls back to perspective)",
    [](const OrthoOptions& o, BuildContext&) { return std::make_shared<OrthoLayered>(o); });
const Registration<RendererFamily, PerspectiveOptions> kPerspective(
    "perspective", "orthorectification of the most nadir view through its ground-plane homography",
    [](const PerspectiveOptions& o, BuildContext&) { return std::make_shared<Perspective>(o); });

}  // namespace
}  // namespace dul
