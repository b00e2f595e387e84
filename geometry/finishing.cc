#include "geometry/finishing.h"

#include <filesystem>
#include <fstream>

#include <torch/script.h>
#include <torch/torch.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <opencv2/xphoto/inpainting.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/io/image_io.h"
#include "core/io/tensor_io.h"

namespace fs = std::filesystem;

namespace dul {

namespace {

// OpenCV's 8-bit Lab: L in [0, 255] (scaled), a and b offset by 128.
cv::Mat to_lab(const cv::Mat& bgr) {
  cv::Mat lab;
  cv::cvtColor(bgr, lab, cv::COLOR_BGR2Lab);
  return lab;
}

// The TorchScript inpainter, with LaMa's conventions (its bin/predict.py): RGB in [0, 1], a
// binary mask with 1 on the holes, the image padded symmetrically (numpy's "symmetric", OpenCV's
// BORDER_REFLECT) to a multiple of `inpaint_pad_multiple` and the result cropped back. Only the
// holes take the model's pixels.
cv::Mat inpaint_torchscript(const cv::Mat& bgr, const cv::Mat& holes, const FinishOptions& o) {
  torch::jit::script::Module m;
  try {
    m = torch::jit::load(o.inpaint_model);
  } catch (const c10::Error& e) {
    throw FormatError(o.inpaint_model + ": cannot load TorchScript inpainter: " + e.what_without_backtrace());
  }
  m.eval();
  const int k = o.inpaint_pad_multiple;
  const int pad_h = (k - bgr.rows % k) % k, pad_w = (k - bgr.cols % k) % k;
  cv::Mat rgb, mask;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  cv::copyMakeBorder(rgb, rgb, 0, pad_h, 0, pad_w, cv::BORDER_REFLECT);
  cv::copyMakeBorder(holes > 0, mask, 0, pad_h, 0, pad_w, cv::BORDER_REFLECT);
  const torch::Tensor img =
      torch::from_blob(rgb.data, {1, rgb.rows, rgb.cols, 3}, torch::kUInt8).permute({0, 3, 1, 2}).to(torch::kFloat) /
      255.0;
  const torch::Tensor m01 =
      torch::from_blob(mask.data, {1, 1, mask.rows, mask.cols}, torch::kUInt8).gt(0).to(torch::kFloat);
  torch::NoGradGuard ng;
  torch::Tensor out;
  try {
    out = m.forward({img * (1 - m01), m01}).toTensor();
  } catch (const std::exception& e) {  // c10::Error, or the TorchScript interpreter's own errors
    const auto* c10e = dynamic_cast<const c10::Error*>(&e);
    throw FormatError(o.inpaint_model + ": the inpainter failed on a " + std::to_string(rgb.cols) + " x " +
                      std::to_string(rgb.rows) + " input: " + (c10e ? c10e->what_without_backtrace() : e.what()));
  }
  if (out.dim() != 4 || out.size(0) != 1 || out.size(1) != 3 || out.size(2) != rgb.rows || out.size(3) != rgb.cols)
    throw FormatError(o.inpaint_model + ": inpainter returned " + shape_string(out.sizes()) + ", expected [1, 3, " +
                      std::to_string(rgb.rows) + ", " + std::to_string(rgb.cols) + "]");
  out = (out.to(torch::kFloat).clamp(0, 1) * 255).round().to(torch::kUInt8).permute({0, 2, 3, 1}).contiguous();
  cv::Mat res_rgb(rgb.rows, rgb.cols, CV_8UC3, out.data_ptr()), res;
  cv::cvtColor(res_rgb(cv::Rect(0, 0, bgr.cols, bgr.rows)), res, cv::COLOR_RGB2BGR);
  cv::Mat merged = bgr.clone();
  res.copyTo(merged, holes);  // only the holes change
  return merged;
}

}  // namespace

ColorStats color_stats(const std::vector<cv::Mat>& images) {
  ColorStats s;
  std::array<double, 3> sum{0, 0, 0}, sq{0, 0, 0};
  double n = 0;
  for (auto& h : s.hist) h.assign(256, 0.0);
  for (const cv::Mat& img : images) {
    const cv::Mat lab = to_lab(img);
    for (int r = 0; r < lab.rows; ++r)
      for (int c = 0; c < lab.cols; ++c) {
        const cv::Vec3b p = lab.at<cv::Vec3b>(r, c);
        for (int k = 0; k < 3; ++k) {
          sum[k] += p[k];
          sq[k] += static_cast<double>(p[k]) * p[k];
          s.hist[k][p[k]] += 1;
        }
        n += 1;
      }
  }
  s.images = static_cast<int>(images.size());
  if (n == 0) return s;
  for (int k = 0; k < 3; ++k) {
    s.mean[k] = sum[k] / n;
    s.stddev[k] = std::sqrt(std::max(1e-6, sq[k] / n - s.mean[k] * s.mean[k]));
    for (double& v : s.hist[k]) v /= n;
  }
  return s;
}

void save_color_stats(const std::string& path, const ColorStats& s) {
  nlohmann::json j;
  j["space"] = "opencv 8-bit Lab";
  j["images"] = s.images;
  j["mean"] = s.mean;
  j["std"] = s.stddev;
  j["hist"] = {s.hist[0], s.hist[1], s.hist[2]};
  write_file_atomic(path, j.dump() + "\n");
}

ColorStats load_reference_stats(const std::string& path, int max_images) {
  if (fs::is_regular_file(path)) {
    std::ifstream in(path);
    nlohmann::json j;
    try {
      in >> j;
      ColorStats s;
      s.images = j.at("images").get<int>();
      s.mean = j.at("mean").get<std::array<double, 3>>();
      s.stddev = j.at("std").get<std::array<double, 3>>();
      for (int k = 0; k < 3; ++k) s.hist[k] = j.at("hist").at(k).get<std::vector<double>>();
      return s;
    } catch (const std::exception& e) {
      throw FormatError(path + ": not a harmonisation stats file: " + e.what());
    }
  }
  if (!fs::is_directory(path))
    throw FormatError(path + ": harmonisation reference is neither a folder nor a stats file");
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(path)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".jpg" || ext == ".jpeg" || ext == ".png")) files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw FormatError(path + ": no images to take reference colours from");
  // An even subsample when the folder is large.
  std::vector<cv::Mat> imgs;
  const size_t step = std::max<size_t>(1, files.size() / static_cast<size_t>(max_images));
  for (size_t k = 0; k < files.size(); k += step) imgs.push_back(read_image(files[k], cv::IMREAD_COLOR));
  return color_stats(imgs);
}

cv::Mat inpaint_holes(const cv::Mat& bgr, const cv::Mat& holes, const FinishOptions& o) {
  if (o.inpaint == InpaintMethod::None || cv::countNonZero(holes) == 0) return bgr;
  if (o.inpaint == InpaintMethod::TorchScript) return inpaint_torchscript(bgr, holes, o);
  cv::Mat out;
  if (o.inpaint == InpaintMethod::Telea || o.inpaint == InpaintMethod::NavierStokes) {
    cv::inpaint(bgr, holes, out, o.inpaint_radius_px,
                o.inpaint == InpaintMethod::Telea ? cv::INPAINT_TELEA : cv::INPAINT_NS);
    return out;
  }
  // xphoto's mask is the other way round: non-zero where the image is known.
  cv::Mat known;
  cv::compare(holes, 0, known, cv::CMP_EQ);
  const int kind = o.inpaint == InpaintMethod::FsrFast   ? cv::xphoto::INPAINT_FSR_FAST
                   : o.inpaint == InpaintMethod::FsrBest ? cv::xphoto::INPAINT_FSR_BEST
                                                         : cv::xphoto::INPAINT_SHIFTMAP;
  if (kind == cv::xphoto::INPAINT_SHIFTMAP) {
    // Shift-map expects an intensity channel and two colour channels (its documentation: CIELab).
    cv::Mat lab;
    cv::cvtColor(bgr, lab, cv::COLOR_BGR2Lab);
    cv::xphoto::inpaint(lab, known, out, kind);
    cv::cvtColor(out, out, cv::COLOR_Lab2BGR);
  } else {
    cv::xphoto::inpaint(bgr, known, out, kind);
  }
  bgr.copyTo(out, known);  // the known pixels exactly as they were (Lab's round trip moves them)
  return out;
}

cv::Mat harmonize(const cv::Mat& bgr, const ColorStats& ref, HarmonizeMethod m, double strength) {
  if (m == HarmonizeMethod::None || ref.empty() || strength <= 0) return bgr;
  const cv::Mat lab = to_lab(bgr);
  const ColorStats own = color_stats({bgr});
  cv::Mat out = lab.clone();
  if (m == HarmonizeMethod::MeanStd) {
    for (int r = 0; r < lab.rows; ++r)
      for (int c = 0; c < lab.cols; ++c) {
        cv::Vec3b& p = out.at<cv::Vec3b>(r, c);
        for (int k = 0; k < 3; ++k) {
          const double z = (p[k] - own.mean[k]) / own.stddev[k];
          p[k] = cv::saturate_cast<uint8_t>(z * ref.stddev[k] + ref.mean[k]);
        }
      }
  } else {
    // Histogram matching per channel: map each level through its CDF to the reference's inverse CDF.
    for (int k = 0; k < 3; ++k) {
      std::array<double, 256> cdf_own{}, cdf_ref{};
      double a = 0, b = 0;
      for (int i = 0; i < 256; ++i) {
        a += own.hist[k][static_cast<size_t>(i)];
        b += ref.hist[k][static_cast<size_t>(i)];
        cdf_own[static_cast<size_t>(i)] = a;
        cdf_ref[static_cast<size_t>(i)] = b;
      }
      std::array<uint8_t, 256> lut{};
      int j = 0;
      for (int i = 0; i < 256; ++i) {
        while (j < 255 && cdf_ref[static_cast<size_t>(j)] < cdf_own[static_cast<size_t>(i)]) ++j;
        lut[static_cast<size_t>(i)] = static_cast<uint8_t>(j);
      }
      for (int r = 0; r < lab.rows; ++r)
        for (int c = 0; c < lab.cols; ++c) {
          cv::Vec3b& p = out.at<cv::Vec3b>(r, c);
          p[k] = lut[p[k]];
        }
    }
  }
  cv::Mat res;
  cv::cvtColor(out, res, cv::COLOR_Lab2BGR);
  if (strength < 1) cv::addWeighted(res, strength, bgr, 1 - strength, 0, res);
  return res;
}

cv::Mat center_crop(const cv::Mat& img, double fraction) {
  if (fraction <= 0) return img;
  const int w = std::max(1, static_cast<int>(std::lround(img.cols * (1 - fraction))));
  const int h = std::max(1, static_cast<int>(std::lround(img.rows * (1 - fraction))));
  return img(cv::Rect((img.cols - w) / 2, (img.rows - h) / 2, w, h)).clone();
}

cv::Mat resize_to(const cv::Mat& img, int size) {
  if (img.cols == size && img.rows == size) return img;
  cv::Mat out;
  const bool shrink = img.cols > size;
  cv::resize(img, out, cv::Size(size, size), 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LANCZOS4);
  return out;
}

}  // namespace dul
