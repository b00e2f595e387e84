// Per-view image transforms from config: resize, and for training random crop, flips, 90-degree
// rotations and colour jitter; then normalisation. Geometric parameters are drawn once per
// sample and applied identically to an image and its aligned priors (edge, semantic, depth), so
// they stay registered; colour jitter touches the image only.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/config/fields.h"
#include "core/runtime/rng.h"

namespace dul {

enum class Interp { Bicubic, Area, Bilinear, Lanczos, Nearest };
inline const EnumTable<Interp>& enum_table(Interp) {
  static const EnumTable<Interp> t = {{"bicubic", Interp::Bicubic},
                                      {"area", Interp::Area},
                                      {"bilinear", Interp::Bilinear},
                                      {"lanczos", Interp::Lanczos},
                                      {"nearest", Interp::Nearest}};
  return t;
}
int cv_interp(Interp i);

struct ColorJitterOptions {
  double brightness = 0.0;  // factor drawn from [1 - b, 1 + b]
  double contrast = 0.0;
  double saturation = 0.0;
  template <class V>
  void visit(V& v) {
    v("brightness", brightness, "brightness factor drawn from [1 - b, 1 + b]");
    v("contrast", contrast, "contrast factor drawn from [1 - c, 1 + c]");
    v("saturation", saturation, "saturation factor drawn from [1 - s, 1 + s]");
  }
  void validate() const {
    require(brightness >= 0 && brightness < 1, "brightness", "must lie in [0, 1), got {}", brightness);
    require(contrast >= 0 && contrast < 1, "contrast", "must lie in [0, 1), got {}", contrast);
    require(saturation >= 0 && saturation < 1, "saturation", "must lie in [0, 1), got {}", saturation);
  }
};

struct ViewTransformOptions {
  int size = 256;  // square output side
  Interp interpolation = Interp::Bicubic;
  int crop_pad = 0;                           // train: reflect-pad by this many px, then random-crop `size`
  double hflip = 0.0;                         // train: probability of a horizontal flip
  double rot90 = 0.0;                         // train: probability of a rotation by 90, 180 or 270 degrees
  ColorJitterOptions jitter;                  // train
  std::array<double, 3> mean{0.5, 0.5, 0.5};  // RGB, applied to x / 255: (x - mean) / std
  std::array<double, 3> std{0.5, 0.5, 0.5};   // the defaults map [0, 255] to [-1, 1] (the VAE's range)

  template <class V>
  void visit(V& v) {
    v("size", size, "output width and height (px)");
    v("interpolation", interpolation, "resize filter: bicubic, area, bilinear, lanczos or nearest");
    v("crop_pad", crop_pad, "training: reflect-pad by this many px, then random-crop back to size");
    v("hflip", hflip, "training: probability of a horizontal flip");
    v("rot90", rot90, "training: probability of a random 90/180/270 degree rotation");
    v("jitter", jitter, "training: colour jitter of the image (not of its priors)");
    v("mean", mean, "RGB mean subtracted from x / 255");
    v("std", std, "RGB standard deviation dividing (x / 255 - mean)");
  }
  void validate() const;
};

struct TransformOptions {
  ViewTransformOptions drone;
  ViewTransformOptions satellite;
  ViewTransformOptions prompt;
  // The prompt is a pseudo-satellite image of the same ground: flipped and rotated with its
  // satellite it stays registered with the target, so the rotations teach the prompt path
  // layout instead of letting it memorise a handful of training prompts.
  bool prompt_follows_satellite = false;
  // A mirrored satellite is the top view of a mirrored world, and that world's UAV view is the
  // UAV image mirrored left-right (the camera mirrored with it; a turn of the world leaves the
  // view unchanged). So a training pair stays a pair of one possible place when the UAV image and
  // its priors flip exactly when the satellite does, whatever the satellite's turn.
  bool drone_mirrors_with_satellite = false;
  // > 1: prompts lie in a reconstruction's own frame; each training pair's satellite is first
  // turned into its prompt's frame, the best of this many turns (datasets/prompt_registration.h),
  // so the model learns to predict the satellite as the prompt sees it (retrieval then meets it at
  // the best of eval.descriptors.satellite_turns). 0 or 1: the satellite as it is.
  int satellite_to_prompt_turns = 0;
  template <class V>
  void visit(V& v) {
    v("drone", drone, "UAV images and their priors");
    v("satellite", satellite, "satellite images");
    v("prompt", prompt, "visual prompts (pseudo-satellite orthophotos)");
    v("prompt_follows_satellite", prompt_follows_satellite,
      "training pairs: the prompt takes its satellite's random flip and rotation (the prompt's own hflip / rot90 are "
      "then unused)");
    v("drone_mirrors_with_satellite", drone_mirrors_with_satellite,
      "training pairs: the UAV image and its priors flip left-right exactly when the satellite flips (the mirrored "
      "world's view; the drone's own hflip is then unused)");
    v("satellite_to_prompt_turns", satellite_to_prompt_turns,
      "training pairs: turn each satellite into its prompt's frame, the best of this many turns by the pixels (0 or 1: "
      "off)");
  }
};

// The random draws of one sample.
struct GeometricDraw {
  int crop_x = 0, crop_y = 0;
  bool flip = false;
  int rot = 0;  // quarter turns
  double brightness = 1, contrast = 1, saturation = 1;
};

GeometricDraw draw_transform(const ViewTransformOptions& o, bool train, Rng& rng);

// Resize (and, with `train`, crop / flip / rotate) one HxWxC image; `interp` overrides the
// configured filter (nearest for label maps).
cv::Mat apply_geometry(const cv::Mat& img, const ViewTransformOptions& o, const GeometricDraw& d, bool train,
                       Interp interp);
// Colour jitter on an 8-bit BGR image.
cv::Mat apply_jitter(const cv::Mat& bgr, const GeometricDraw& d);

}  // namespace dul
