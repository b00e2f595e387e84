// The orthophoto's finishing steps: hole filling by inpainting (OpenCV Telea or Navier-Stokes,
// OpenCV contrib's xphoto, or a TorchScript inpainter such as an exported LaMa), style harmonisation towards satellite
// colour statistics (mean and standard deviation, or histogram matching, in Lab), the fixed
// centre crop, and the resize to the output size.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/config/fields.h"

namespace dul {

// telea and navier_stokes diffuse the hole's border inwards (radial smears over large holes);
// fsr_fast and fsr_best are OpenCV contrib's frequency-selective reconstruction (xphoto), which
// continues the texture around a hole; shiftmap copies patches from elsewhere in the image.
enum class InpaintMethod { None, Telea, NavierStokes, FsrFast, FsrBest, ShiftMap, TorchScript };
inline const EnumTable<InpaintMethod>& enum_table(InpaintMethod) {
  static const EnumTable<InpaintMethod> t = {{"none", InpaintMethod::None},
                                             {"telea", InpaintMethod::Telea},
                                             {"navier_stokes", InpaintMethod::NavierStokes},
                                             {"fsr_fast", InpaintMethod::FsrFast},
                                             {"fsr_best", InpaintMethod::FsrBest},
                                             {"shiftmap", InpaintMethod::ShiftMap},
                                             {"torchscript", InpaintMethod::TorchScript}};
  return t;
}
enum class HarmonizeMethod { None, MeanStd, Histogram };
inline const EnumTable<HarmonizeMethod>& enum_table(HarmonizeMethod) {
  static const EnumTable<HarmonizeMethod> t = {{"none", HarmonizeMethod::None},
                                               {"mean_std", HarmonizeMethod::MeanStd},
                                               {"histogram", HarmonizeMethod::Histogram}};
  return t;
}

struct FinishOptions {
  InpaintMethod inpaint = InpaintMethod::Telea;
  double inpaint_radius_px = 3;
  std::string inpaint_model;     // TorchScript file: forward(image [1,3,H,W] in [0,1], mask [1,1,H,W]) -> [1,3,H,W]
  int inpaint_pad_multiple = 8;  // LaMa's pad_out_to_modulo: its generator downsamples 3 times
  HarmonizeMethod harmonize = HarmonizeMethod::MeanStd;
  std::string reference;       // folder of satellite images, or a stats JSON written by dul (empty: no harmonisation)
  double strength = 1.0;       // blend between the original (0) and the harmonised (1) colours
  double crop_fraction = 0.2;  // removed in total: the central (1 - f) of each side is kept
  int output_size = 256;

  template <class V>
  void visit(V& v) {
    v("inpaint", inpaint,
      "hole filling: none, telea, navier_stokes, fsr_fast, fsr_best, shiftmap (OpenCV contrib's xphoto) or "
      "torchscript");
    v("inpaint_radius_px", inpaint_radius_px, "neighbourhood radius of OpenCV's inpainting (px)");
    v("inpaint_model", inpaint_model,
      "TorchScript inpainter (image [1,3,H,W] RGB in [0,1], mask [1,1,H,W] 1 = hole) for inpaint: torchscript; "
      "scripts/export_lama.py exports big-lama");
    v("inpaint_pad_multiple", inpaint_pad_multiple,
      "torchscript: the image is padded (symmetric) to a multiple of this before the model and cropped after (LaMa: "
      "8)");
    v("harmonize", harmonize, "colour harmonisation towards the reference: none, mean_std or histogram (Lab)");
    v("reference", reference, "satellite images folder, or a harmonisation stats JSON; empty: no harmonisation");
    v("strength", strength, "blend of the harmonised colours: 0 keeps the original, 1 the harmonised");
    v("crop_fraction", crop_fraction, "fixed centre crop: this fraction of each side is removed (half on each edge)");
    v("output_size", output_size, "width and height of the written orthophoto (px)");
  }
  void validate() const {
    require(crop_fraction >= 0 && crop_fraction < 1, "crop_fraction", "must lie in [0, 1)");
    require(output_size >= 8, "output_size", "must be >= 8");
    require(strength >= 0 && strength <= 1, "strength", "must lie in [0, 1]");
    require(inpaint_radius_px > 0, "inpaint_radius_px", "must be > 0, got {}", inpaint_radius_px);
    require(inpaint_pad_multiple >= 1 && inpaint_pad_multiple <= 256, "inpaint_pad_multiple",
            "must lie in [1, 256], got {}", inpaint_pad_multiple);
    require(inpaint != InpaintMethod::TorchScript || !inpaint_model.empty(), "inpaint_model",
            "inpaint: torchscript needs a model file");
  }
};

// Lab statistics of a set of satellite images: per-channel mean and standard deviation, and
// 256-bin histograms for histogram matching.
struct ColorStats {
  std::array<double, 3> mean{0, 0, 0}, stddev{1, 1, 1};
  std::array<std::vector<double>, 3> hist;  // normalised
  int images = 0;
  bool empty() const { return images == 0; }
};

ColorStats color_stats(const std::vector<cv::Mat>& bgr_images);
// A folder of images (every jpg/png below it, up to `max_images`), or a JSON written by save_color_stats.
ColorStats load_reference_stats(const std::string& path, int max_images = 500);
void save_color_stats(const std::string& path, const ColorStats& s);

cv::Mat inpaint_holes(const cv::Mat& bgr, const cv::Mat& holes, const FinishOptions& o);
cv::Mat harmonize(const cv::Mat& bgr, const ColorStats& ref, HarmonizeMethod m, double strength);
cv::Mat center_crop(const cv::Mat& img, double fraction);
cv::Mat resize_to(const cv::Mat& img, int size);

}  // namespace dul
