#include "core/runtime/op_shares.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <ATen/record_function.h>
#include <fmt/format.h>

namespace dul {

namespace {

using Clock = std::chrono::steady_clock;

struct Frame {
  Clock::time_point start;
  double children_s = 0;
  std::string key;  // By::Shape only: the name and the input shapes
};

thread_local std::vector<Frame> t_stack;
std::mutex g_mutex;
std::map<std::string, double> g_self;

// "aten::mm [1024, 320] [320, 320]": the sizes of the tensor inputs, in order.
std::string shape_key(const at::RecordFunction& fn) {
  std::string key = fn.name();
  for (const c10::IValue& v : fn.inputs()) {
    if (!v.isTensor() || !v.toTensor().defined()) continue;
    key += " [";
    const auto sizes = v.toTensor().sizes();
    for (size_t i = 0; i < sizes.size(); ++i) key += (i ? ", " : "") + std::to_string(sizes[i]);
    key += "]";
  }
  return key;
}

std::unique_ptr<at::ObserverContext> on_start(const at::RecordFunction&) {
  t_stack.push_back({Clock::now(), 0, {}});
  return nullptr;
}

std::unique_ptr<at::ObserverContext> on_start_shapes(const at::RecordFunction& fn) {
  t_stack.push_back({Clock::now(), 0, shape_key(fn)});
  return nullptr;
}

void on_end(const at::RecordFunction& fn, at::ObserverContext*) {
  if (t_stack.empty()) return;  // began before recording did
  const Frame f = t_stack.back();
  t_stack.pop_back();
  const double total = std::chrono::duration<double>(Clock::now() - f.start).count();
  if (!t_stack.empty()) t_stack.back().children_s += total;
  std::lock_guard<std::mutex> lock(g_mutex);
  g_self[f.key.empty() ? std::string(fn.name()) : f.key] += total - f.children_s;
}

}  // namespace

OpShares::OpShares(By by) {
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_self.clear();
  }
  const bool shapes = by == By::Shape;
  handle_ = at::addGlobalCallback(at::RecordFunctionCallback(shapes ? on_start_shapes : on_start, on_end)
                                      .needsInputs(shapes)
                                      .scopes({at::RecordScope::FUNCTION, at::RecordScope::BACKWARD_FUNCTION}));
}

OpShares::~OpShares() { at::removeCallback(handle_); }

std::vector<std::pair<std::string, double>> OpShares::self_seconds() const {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::vector<std::pair<std::string, double>> out(g_self.begin(), g_self.end());
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  return out;
}

std::string OpShares::table(int top) const {
  const auto all = self_seconds();
  double total = 0;
  for (const auto& [n, s] : all) total += s;
  std::string out;
  double rest = 0;
  for (size_t i = 0; i < all.size(); ++i) {
    if (static_cast<int>(i) < top)
      out +=
          fmt::format("    {:<64} {:6.1f}%  {:8.3f} s\n", all[i].first, 100.0 * all[i].second / total, all[i].second);
    else
      rest += all[i].second;
  }
  if (rest > 0)
    out += fmt::format("    {:<64} {:6.1f}%  {:8.3f} s\n", fmt::format("({} other ops)", all.size() - top),
                       100.0 * rest / total, rest);
  return out;
}

}  // namespace dul
