// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "datasets/transforms.h"

#include <opencv2/imgproc.hpp>

namespace dul {

int cv_interp(Interp i) {
  switch (i) {
    case Interp::Bicubic:
      return cv::INTER_CUBIC;
    case Interp::Area:
      return cv::INTER_AREA;
    case Interp::Bilinear:
      return cv::INTER_LINEAR;
    case Interp::Lanczos:
      return cv::INTER_LANCZOS4;
    case Interp::Nearest:
      return cv::INTER_NEAREST;
  }
  return cv::INTER_LINEAR;
}

void ViewTransformOptions::validate() const {
  require(size >= 8 && size <= 4096, "size", "must lie in [8, 4096], got {}", size);
  require(crop_pad >= 0 && crop_pad < size, "crop_pad", "must lie in [0, size), got {}", crop_pad);
  require(hflip >= 0 && hflip <= 1, "hflip", "is a probability, got {}", hflip);
  require(rot90 >= 0 && rot90 <= 1, "rot90", "is a probability, got {}", rot90);
  for (double s : std) require(s > 0, "std", "entries must be > 0");
}

GeometricDraw draw_transform(const ViewTransformOptions& o, bool train, Rng& rng) {
  GeometricDraw d;
  if (!train) return d;
  // Every draw is made whatever the options, so enabling one option does not shift the others.
  const double cx = rng.uniform(0, 1), cy = rng.uniform(0, 1), f = rng.uniform(0, 1), r = rng.uniform(0, 1);
  const int quarter = rng.range(1, 3);
  const double b = rng.uniform(-1, 1), c = rng.uniform(-1, 1), s = rng.uniform(-1, 1);
  d.crop_x = static_cast<int>(cx * (2 * o.crop_pad + 1));
  d.crop_y = static_cast<int>(cy * (2 * o.crop_pad + 1));
  d.flip = f < o.hflip;
  d.rot = r < o.rot90 ? quarter : 0;
  d.brightness = 1 + b * o.jitter.brightness;
  d.contrast = 1 + c * o.jitter.contrast;
  d.saturation = 1 + s * o.jitter.saturation;
  return d;
}

cv::Mat apply_geometry(const cv::Mat& img, const ViewTransformOptions& o, const GeometricDraw& d, bool train,
                       Interp interp) {
  cv::Mat out;
  if (img.rows == o.size && img.cols == o.size) {
    out = img.clone();
  } else {
    cv::resize(img, out, cv::Size(o.size, o.size), 0, 0, cv_interp(interp));
  }
  if (!train) return out;
  if (o.crop_pad > 0) {
    cv::Mat padded;
    cv::copyMakeBorder(out, padded, o.crop_pad, o.crop_pad, o.crop_pad, o.crop_pad, cv::BORDER_REFLECT_101);
    out = padded(cv::Rect(d.crop_x, d.crop_y, o.size, o.size)).clone();
  }
  if (d.flip) cv::flip(out, out, 1);
  if (d.rot == 1) cv::rotate(out, out, cv::ROTATE_90_CLOCKWISE);
  if (d.rot == 2) cv::rotate(out, out, cv::ROTATE_180);
  if (d.rot == 3) cv::rotate(out, out, cv::ROTATE_90_COUNTERCLOCKWISE);
  return out;
}

cv::Mat apply_jitter(const cv::Mat& bgr, const GeometricDraw& d) {
  if (d.brightness == 1 && d.contrast == 1 && d.saturation == 1) return bgr;
  cv::Mat f;
  bgr.convertTo(f, CV_32FC3);
  f *= d.brightness;
  cv::Mat grey;
  cv::cvtColor(f, grey, cv::COLOR_BGR2GRAY);
  const double mean = cv::mean(grey)[0];
  f = (f - cv::Scalar::all(mean)) * d.contrast + cv::Scalar::all(mean);
  cv::cvtColor(f, grey, cv::COLOR_BGR2GRAY);
  cv::Mat grey3;
  cv::cvtColor(grey, grey3, cv::COLOR_GRAY2BGR);
  f = grey3 + (f - grey3) * d.saturation;
  cv::Mat out;
  f.convertTo(out, CV_8UC3);
  return out;
}

}  // namespace dul
