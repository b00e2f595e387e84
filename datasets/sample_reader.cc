#include "datasets/sample_reader.h"

#include <filesystem>

#include <torch/torch.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/io/image_io.h"
#include "datasets/image_turns.h"

namespace fs = std::filesystem;

namespace dul {

torch::Tensor image_to_tensor(const cv::Mat& bgr, const ViewTransformOptions& o) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  torch::Tensor t =
      torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8).permute({2, 0, 1}).to(torch::kFloat);
  t = t / 255.0;
  auto mean = torch::tensor({o.mean[0], o.mean[1], o.mean[2]}, torch::kFloat).view({3, 1, 1});
  auto std = torch::tensor({o.std[0], o.std[1], o.std[2]}, torch::kFloat).view({3, 1, 1});
  return ((t - mean) / std).contiguous();
}

cv::Mat tensor_to_image(const torch::Tensor& chw, const ViewTransformOptions& o) {
  auto mean = torch::tensor({o.mean[0], o.mean[1], o.mean[2]}, torch::kFloat).view({3, 1, 1});
  auto std = torch::tensor({o.std[0], o.std[1], o.std[2]}, torch::kFloat).view({3, 1, 1});
  torch::Tensor t = ((chw.detach().to(torch::kCPU, torch::kFloat) * std + mean) * 255.0).clamp(0, 255).round();
  t = t.to(torch::kUInt8).permute({1, 2, 0}).contiguous();
  cv::Mat rgb(static_cast<int>(t.size(0)), static_cast<int>(t.size(1)), CV_8UC3, t.data_ptr());
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

namespace {

// A semantic id map to one channel: ids scattered over grey levels (0 stays 0), so regions stay
// distinct whether the ids are classes or instances.
cv::Mat semantic_to_float(const cv::Mat& ids) {
  cv::Mat f(ids.size(), CV_32F);
  for (int r = 0; r < ids.rows; ++r)
    for (int c = 0; c < ids.cols; ++c) {
      const int id = ids.depth() == CV_16U ? ids.at<uint16_t>(r, c) : ids.at<uint8_t>(r, c);
      f.at<float>(r, c) = id == 0 ? 0.0f : static_cast<float>((id * 97) % 251 + 1) / 251.0f;
    }
  return f;
}

cv::Mat to_unit_float(const cv::Mat& m) {
  cv::Mat f;
  m.convertTo(f, CV_32F, m.depth() == CV_16U ? 1.0 / 65535.0 : 1.0 / 255.0);
  return f;
}

torch::Tensor plane(const cv::Mat& f32) {
  return torch::from_blob(const_cast<float*>(f32.ptr<float>()), {f32.rows, f32.cols}, torch::kFloat).clone();
}

}  // namespace

SampleReader::SampleReader(TransformOptions transform, BadSamplePolicy policy, BadSampleLog* log, bool need_prompt,
                           std::shared_ptr<const TextPromptTable> text)
    : t_(std::move(transform)), policy_(policy), log_(log), need_prompt_(need_prompt), text_(std::move(text)) {}

template <class F>
auto SampleReader::guarded(const std::string& what, F f) const -> std::optional<decltype(f())> {
  try {
    return f();
  } catch (const FormatError& e) {
    if (policy_ == BadSamplePolicy::Error) throw;
    if (log_) log_->record(e.what());
    return std::nullopt;
  }
}

DroneSample SampleReader::read_drone(const DroneItem& item, uint64_t seed, bool train,
                                     const GeometricDraw* turn) const {
  Rng rng(seed);
  const cv::Mat img = read_image(item.image, cv::IMREAD_COLOR);
  GeometricDraw g = draw_transform(t_.drone, train, rng);
  if (turn && t_.drone_mirrors_with_satellite) g.flip = turn->flip;
  DroneSample s;
  s.label = item.label;
  s.image = image_to_tensor(apply_jitter(apply_geometry(img, t_.drone, g, train, t_.drone.interpolation), g), t_.drone);

  const int H = t_.drone.size;
  s.priors = torch::zeros({3, H, H});
  s.prior_mask = torch::zeros({3});
  for (int k = 0; k < 3; ++k) {
    const std::string& p = item.priors[static_cast<size_t>(k)];
    if (p.empty() || !fs::exists(p)) continue;  // missing prior: masked out, not an error
    const cv::Mat m = read_image(p, cv::IMREAD_UNCHANGED);
    if (m.rows != img.rows || m.cols != img.cols)
      throw FormatError(p + ": prior is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) + " but its image " +
                        item.image + " is " + std::to_string(img.cols) + "x" + std::to_string(img.rows));
    if (m.channels() != 1)
      throw FormatError(p + ": a prior map must have one channel, found " + std::to_string(m.channels()));
    cv::Mat f;
    if (k == kPriorSemantic) {
      f = apply_geometry(semantic_to_float(m), t_.drone, g, train, Interp::Nearest);
    } else {
      f = apply_geometry(to_unit_float(m), t_.drone, g, train, k == kPriorEdge ? Interp::Area : Interp::Bilinear);
    }
    s.priors[k].copy_(plane(f));
    s.prior_mask[k] = 1.0f;
  }

  if (need_prompt_ && !item.text_key.empty()) {
    if (!text_) throw Error(item.image + ": a text prompt is named but no token table was given to the reader");
    s.prompt = text_->at(item.text_key);
  } else if (need_prompt_) {
    if (item.prompt.empty())
      throw FormatError(item.image +
                        ": no visual prompt (set the dataset's prompts_root, or run `dul render-dataset`)");
    if (!fs::exists(item.prompt)) throw FormatError(item.prompt + ": visual prompt missing for " + item.image);
    const cv::Mat pr = read_image(item.prompt, cv::IMREAD_COLOR);
    Rng prng(derive_seed(seed, 1, 0));
    GeometricDraw pg = draw_transform(t_.prompt, train, prng);
    if (turn && t_.prompt_follows_satellite) {
      pg.flip = turn->flip;
      pg.rot = turn->rot;
    }
    s.prompt =
        image_to_tensor(apply_jitter(apply_geometry(pr, t_.prompt, pg, train, t_.prompt.interpolation), pg), t_.prompt);
  }
  return s;
}

std::optional<DroneSample> SampleReader::drone(const DroneItem& item, uint64_t seed, bool train) const {
  return guarded(item.image, [&] { return read_drone(item, seed, train); });
}

SatelliteSample SampleReader::read_satellite(const SatelliteItem& item, uint64_t seed, bool train,
                                             double turn_deg) const {
  Rng rng(seed);
  const cv::Mat img = turn_image(read_image(item.image, cv::IMREAD_COLOR), turn_deg);
  const GeometricDraw g = draw_transform(t_.satellite, train, rng);
  SatelliteSample s;
  s.label = item.label;
  s.image = image_to_tensor(apply_jitter(apply_geometry(img, t_.satellite, g, train, t_.satellite.interpolation), g),
                            t_.satellite);
  return s;
}

std::optional<SatelliteSample> SampleReader::satellite(const SatelliteItem& item, uint64_t seed, bool train) const {
  return guarded(item.image, [&] { return read_satellite(item, seed, train, 0.0); });
}

std::optional<TrainSample> SampleReader::pair(const DroneItem& d, const SatelliteItem& s, uint64_t seed,
                                              bool train) const {
  const uint64_t sat_seed = derive_seed(seed, 3, 0);
  const bool shared = train && (t_.prompt_follows_satellite || t_.drone_mirrors_with_satellite);
  GeometricDraw turn;
  if (shared) {
    Rng rng(sat_seed);  // the satellite's own draw, as satellite() makes it below
    turn = draw_transform(t_.satellite, train, rng);
  }
  auto dr = guarded(d.image, [&] { return read_drone(d, derive_seed(seed, 2, 0), train, shared ? &turn : nullptr); });
  if (!dr) return std::nullopt;
  double turn_deg = 0;
  if (sat_turns_) {
    auto it = sat_turns_->find(d.prompt);
    if (it != sat_turns_->end()) turn_deg = it->second;
  }
  auto sa = guarded(s.image, [&] { return read_satellite(s, sat_seed, train, turn_deg); });
  if (!sa) return std::nullopt;
  return TrainSample{std::move(*dr), std::move(*sa)};
}

TrainBatch read_train_batch(CrossViewDataset& data, const SampleReader& reader, const std::vector<size_t>& idx,
                            uint64_t seed, int64_t epoch) {
  std::vector<DroneSample> drones;
  std::vector<SatelliteSample> sats;
  TrainBatch b;
  const auto& pr = data.train_pairs();
  for (size_t i : idx) {
    auto s = reader.pair(data.train_drone()[pr[i].drone], data.train_satellite()[pr[i].satellite],
                         derive_seed(seed, static_cast<uint64_t>(epoch), i), true);
    if (!s) continue;
    drones.push_back(std::move(s->drone));
    sats.push_back(std::move(s->satellite));
    b.indices.push_back(i);
  }
  b.drone = collate(drones);
  b.satellite = collate(sats);
  return b;
}

DroneBatch collate(const std::vector<DroneSample>& s) {
  DroneBatch b;
  if (s.empty()) return b;
  std::vector<torch::Tensor> im, pr, mk, pt;
  std::vector<int64_t> lab;
  for (const auto& x : s) {
    im.push_back(x.image);
    pr.push_back(x.priors);
    mk.push_back(x.prior_mask);
    if (x.prompt.defined()) pt.push_back(x.prompt);
    lab.push_back(x.label);
  }
  b.image = torch::stack(im);
  b.priors = torch::stack(pr);
  b.prior_mask = torch::stack(mk);
  if (pt.size() == s.size()) b.prompt = torch::stack(pt);
  b.label = torch::tensor(lab, torch::kInt64);
  return b;
}

SatelliteBatch collate(const std::vector<SatelliteSample>& s) {
  SatelliteBatch b;
  if (s.empty()) return b;
  std::vector<torch::Tensor> im;
  std::vector<int64_t> lab;
  for (const auto& x : s) {
    im.push_back(x.image);
    lab.push_back(x.label);
  }
  b.image = torch::stack(im);
  b.label = torch::tensor(lab, torch::kInt64);
  return b;
}

}  // namespace dul
