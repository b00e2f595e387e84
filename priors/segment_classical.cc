// segment_classical: a semantic prior with OpenCV alone, so the pipeline runs without any model
// file: Felzenszwalb's graph-based segmentation (OpenCV ximgproc) into regions, written as an id
// map. It finds colour-coherent regions, not objects, and is markedly weaker than SAM's masks;
// use the torchscript source with an exported SAM when one is available.
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/segmentation.hpp>
#include "core/registry/build_context.h"
#include "priors/segment_classical_options.h"

#include "priors/prior_source.h"

namespace dul {
namespace {

class SegmentClassical final : public PriorSource {
 public:
  explicit SegmentClassical(SegmentOptions o) : o_(o) {}
  std::optional<PriorMap> compute(const PriorInput& in) override {
    cv::Mat small = in.bgr;
    const int side = std::max(in.bgr.cols, in.bgr.rows);
    if (side > o_.max_side)
      cv::resize(in.bgr, small, cv::Size(), o_.max_side / double(side), o_.max_side / double(side), cv::INTER_AREA);
    const int min_size = std::max(4, static_cast<int>(o_.min_size_fraction * small.rows * small.cols));
    auto seg = cv::ximgproc::segmentation::createGraphSegmentation(o_.sigma, static_cast<float>(o_.k), min_size);
    cv::Mat labels;
    seg->processImage(small, labels);  // CV_32S, 0..N-1
    double maxv = 0;
    cv::minMaxLoc(labels, nullptr, &maxv);
    cv::Mat ids;
    labels.convertTo(ids, maxv + 1 > 255 ? CV_16U : CV_8U, 1, 1);  // 0 stays "no region"
    PriorMap m;
    if (ids.size() != in.bgr.size())
      cv::resize(ids, m.map, in.bgr.size(), 0, 0, cv::INTER_NEAREST);
    else
      m.map = ids;
    m.meta["regions"] = static_cast<int>(maxv) + 1;
    m.meta["source"] = "felzenszwalb graph segmentation";
    return m;
  }

 private:
  SegmentOptions o_;
};

const Registration<PriorFamily, SegmentOptions> kSegment(kSegmentSchema,
                                                         [](const SegmentOptions& o, BuildContext& ctx) {
                                                           prior_kind(ctx, "segment_classical", {kPriorSemantic});
                                                           return std::make_shared<SegmentClassical>(o);
                                                         });

}  // namespace
}  // namespace dul
