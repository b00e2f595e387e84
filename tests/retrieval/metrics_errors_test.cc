// Bad inputs to the metric code: each error names what is wrong, in the words of the inputs.
#include <gtest/gtest.h>

#include <torch/torch.h>

#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "retrieval/evaluator.h"
#include "retrieval/metrics.h"

namespace dul {
namespace {

TEST(Metrics, BadInputsAreNamed) {
  auto expect_error = [](auto fn, const std::string& part) {
    try {
      fn();
      ADD_FAILURE() << "no error, expected: " << part;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  torch::Tensor q = torch::randn({3, 4}), g = torch::randn({5, 4});
  std::vector<int64_t> ql = {1, 2, 3}, gl = {1, 2, 3, 4, 5};
  expect_error([&] { evaluate(q, {1, 2}, g, gl, Protocol::official); }, "2 query labels for 3 query descriptors");
  expect_error([&] { evaluate(q, ql, g, {1}, Protocol::official); }, "1 gallery labels for 5 gallery descriptors");
  expect_error(
      [&] {
        evaluate(q, ql, torch::randn({5, 3}), gl, Protocol::official);
      },
      "4 dimensions but gallery descriptors 3");
  torch::Tensor nan = g.clone();
  nan[3][1] = std::numeric_limits<float>::quiet_NaN();
  expect_error([&] { evaluate(q, ql, nan, gl, Protocol::official); }, "gallery descriptors: row 3 holds a NaN");
  expect_error([&] { evaluate(torch::randn({3}), ql, g, gl, Protocol::official); },
               "query descriptors: expected a 2-D");
  expect_error([&] { labels_from_tensor(torch::zeros({3}), "query labels"); }, "labels must be integers");
  expect_error([&] { parse_protocol("offical"); }, "choices: official, sample4geo");
}

}  // namespace
}  // namespace dul
