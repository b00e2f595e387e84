#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "datasets/image_turns.h"
#include "datasets/prompt_registration.h"

namespace dul {
namespace {

TEST(PromptRegistration, FindsTheTurnThatBringsTheSatelliteIntoThePromptsFrame) {
  cv::Mat sat(64, 64, CV_8UC3, cv::Scalar(60, 140, 70));
  cv::rectangle(sat, cv::Rect(14, 20, 26, 12), cv::Scalar(200, 200, 210), cv::FILLED);
  cv::rectangle(sat, cv::Rect(40, 40, 10, 16), cv::Scalar(40, 40, 160), cv::FILLED);
  for (double truth : {0.0, 35.0, 150.0, 290.0}) {
    cv::Mat prompt = turn_image(sat, truth);
    prompt.convertTo(prompt, -1, 0.8, 20);  // another sensor's gain and offset
    double score = 0;
    const double found = register_satellite_to_prompt(prompt, sat, 72, &score);
    EXPECT_LE(std::abs(std::remainder(found - truth, 360.0)), 5.0) << truth;
    EXPECT_GT(score, 0.9);
  }
}

}  // namespace
}  // namespace dul
