// The renderer plugins: ortho_layered (the full stage-1 pipeline, with the fallback) and
// perspective (the fallback alone, e.g. for the perspective-only ablation).
#include "core/registry/build_context.h"
#include "geometry/ortho_pipeline.h"
#include "geometry/renderers_options.h"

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

const Registration<RendererFamily, OrthoOptions> kOrtho(kOrthoSchema, [](const OrthoOptions& o, BuildContext&) {
  return std::make_shared<OrthoLayered>(o);
});
const Registration<RendererFamily, PerspectiveOptions> kPerspective(kPerspectiveSchema,
                                                                    [](const PerspectiveOptions& o, BuildContext&) {
                                                                      return std::make_shared<Perspective>(o);
                                                                    });

}  // namespace
}  // namespace dul
