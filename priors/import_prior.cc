// import: priors computed elsewhere, from a folder mirroring the image tree:
// <root>/<image path minus extension><suffix>.png or .npy. Depth is re-normalised to the prior
// format; edges are thresholded to 0/255; semantic ids are kept.
#include <filesystem>
#include "core/registry/build_context.h"
#include "priors/import_prior_options.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/formats/npy.h"
#include "core/io/image_io.h"
#include "priors/depth_normalize.h"
#include "priors/prior_source.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

class Import final : public PriorSource {
 public:
  Import(ImportOptions o, int kind) : o_(std::move(o)), kind_(kind) {}
  std::optional<PriorMap> compute(const PriorInput& in) override {
    const fs::path rel(in.rel);
    const std::string suffix =
        o_.suffix.empty() ? std::string(".") + kPriorNames[static_cast<size_t>(kind_)] : o_.suffix;
    const fs::path base = fs::path(o_.root) / rel.parent_path() / (rel.stem().string() + suffix);
    cv::Mat raw;
    std::string file;
    if (fs::exists(base.string() + ".png")) {
      file = base.string() + ".png";
      raw = read_image(file, cv::IMREAD_UNCHANGED);
      if (raw.channels() != 1) throw FormatError(file + ": an imported prior must have one channel");
    } else if (fs::exists(base.string() + ".npy")) {
      file = base.string() + ".npy";
      const NpyArray a = read_npy(file);
      if (a.shape.size() != 2) throw FormatError(file + ": an imported prior must be a 2-D array");
      raw = cv::Mat(static_cast<int>(a.shape[0]), static_cast<int>(a.shape[1]), CV_32F);
      std::memcpy(raw.data, a.f32.data(), a.f32.size() * sizeof(float));
    } else {
      return std::nullopt;  // missing: masked downstream
    }
    if (raw.rows != in.bgr.rows || raw.cols != in.bgr.cols)
      throw FormatError(file + ": prior is " + std::to_string(raw.cols) + "x" + std::to_string(raw.rows) +
                        " but its image " + in.image + " is " + std::to_string(in.bgr.cols) + "x" +
                        std::to_string(in.bgr.rows));
    PriorMap m;
    m.meta["source"] = "import " + file;
    cv::Mat f;
    raw.convertTo(f, CV_32F);
    if (kind_ == kPriorDepth) {
      m.map = normalize_depth(f, o_.normalization, o_.space, m.meta);
    } else if (kind_ == kPriorEdge) {
      cv::threshold(f, f, raw.depth() == CV_32F ? 0.5 : 127, 255, cv::THRESH_BINARY);
      f.convertTo(m.map, CV_8U);
    } else {
      double maxv = 0;
      cv::minMaxLoc(f, nullptr, &maxv);
      f.convertTo(m.map, maxv > 255 ? CV_16U : CV_8U);
    }
    return m;
  }

 private:
  ImportOptions o_;
  int kind_;
};

const Registration<PriorFamily, ImportOptions> kImport(kImportSchema, [](const ImportOptions& o, BuildContext& ctx) {
  return std::make_shared<Import>(o, prior_kind(ctx, "import", {kPriorEdge, kPriorSemantic, kPriorDepth}));
});

}  // namespace
}  // namespace dul
