#include "datasets/prompt_registration.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/image_io.h"
#include "core/runtime/parallel.h"
#include "datasets/image_turns.h"

namespace dul {
namespace {

constexpr int kSide = 24;

// The image at kSide px, float, minus its mean colour inside the disc, zero outside it.
cv::Mat signature(const cv::Mat& img) {
  cv::Mat small, f;
  cv::resize(img, small, cv::Size(kSide, kSide), 0, 0, cv::INTER_AREA);
  small.convertTo(f, CV_32FC3);
  cv::Mat disc = cv::Mat::zeros(kSide, kSide, CV_8U);
  cv::circle(disc, cv::Point(kSide / 2, kSide / 2), kSide / 2, cv::Scalar(255), cv::FILLED);
  const cv::Scalar mean = cv::mean(f, disc);
  f -= mean;
  cv::Mat out = cv::Mat::zeros(f.size(), f.type());
  f.copyTo(out, disc);
  return out;
}

double cosine(const cv::Mat& a, const cv::Mat& b) { return a.dot(b) / std::max(1e-12, cv::norm(a) * cv::norm(b)); }

}  // namespace

double register_satellite_to_prompt(const cv::Mat& prompt, const cv::Mat& satellite, int turns, double* score) {
  const cv::Mat p = signature(prompt);
  double best = -2, best_angle = 0;
  for (double a : turn_angles(turns)) {
    const double c = cosine(p, signature(turn_image(satellite, a)));
    if (c > best) {
      best = c;
      best_angle = a;
    }
  }
  if (score) *score = best;
  return best_angle;
}

std::map<std::string, double> register_satellites_to_prompts(const std::vector<DroneItem>& drones,
                                                             const std::vector<SatelliteItem>& satellites, int turns,
                                                             int jobs) {
  std::map<int64_t, std::string> sat_of;
  for (const auto& s : satellites) sat_of.emplace(s.label, s.image);
  std::map<std::string, std::string> pairs;  // prompt -> satellite
  for (const auto& d : drones) {
    auto it = sat_of.find(d.label);
    if (!d.prompt.empty() && it != sat_of.end()) pairs.emplace(d.prompt, it->second);
  }
  std::vector<std::pair<std::string, std::string>> list(pairs.begin(), pairs.end());
  std::vector<double> angle(list.size());
  parallel_for(static_cast<int64_t>(list.size()), jobs, [&](int64_t k) {
    const auto& [prompt, sat] = list[static_cast<size_t>(k)];
    angle[static_cast<size_t>(k)] =
        register_satellite_to_prompt(read_image(prompt, cv::IMREAD_COLOR), read_image(sat, cv::IMREAD_COLOR), turns);
  });
  std::map<std::string, double> out;
  for (size_t k = 0; k < list.size(); ++k) out[list[k].first] = angle[k];
  return out;
}

}  // namespace dul
