// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/runtime/progress.h"

#include "core/error.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <fmt/format.h>

#include "core/runtime/env_switch.h"
#include "core/runtime/log.h"

namespace dul {

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  auto t = static_cast<int64_t>(s + 0.5);
  int64_t h = t / 3600, m = (t / 60) % 60, sec = t % 60;
  return h ? fmt::format("{}:{:02}:{:02}", h, m, sec) : fmt::format("{:02}:{:02}", m, sec);
}

namespace {
// "" when unset: the bar where stderr is a terminal.
std::string progress_env() { return env_choice("DUL_PROGRESS", {"0", "1"}, "", "0 (log lines) or 1 (a redrawn bar)"); }
}  // namespace

void check_progress_env() { progress_env(); }

Progress::Progress(std::string label, int64_t total, ProgressOptions opts)
    : label_(std::move(label)), total_(total), opts_(std::move(opts)) {
  if (opts_.terminal >= 0) {
    tty_ = opts_.terminal == 1;
  } else if (const std::string env = progress_env(); !env.empty()) {
    tty_ = env == "1";  // checked by check_progress_env when the command started
  } else {
    tty_ = stderr_is_tty();
  }
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

Progress::~Progress() { finish(); }

void Progress::advance(int64_t n) {
  done_ += n;
  maybe_draw(false);
}

void Progress::set_values(std::vector<std::pair<std::string, double>> values) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    values_ = std::move(values);
  }
  maybe_draw(false);
}

void Progress::set_total(int64_t total) { total_ = total; }

std::string Progress::status_line() const {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const int64_t done = done_.load(), total = total_.load();
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  std::string line = label_;
  if (total > 0) {
    const double frac = std::min(1.0, static_cast<double>(done) / total);
    const int fill = static_cast<int>(frac * opts_.bar_width);
    line += fmt::format(" {:3.0f}% |{}{}| {}/{}", 100 * frac, std::string(fill, '#'),
                        std::string(opts_.bar_width - fill, '.'), done, total);
    const double eta = rate > 0 ? (total - done) / rate : NAN;
    line += fmt::format(" [{}<{}, {:.3g} {}/s]", format_duration(elapsed), format_duration(eta), rate, opts_.unit);
  } else {
    line += fmt::format(" {} [{}, {:.3g} {}/s]", done, format_duration(elapsed), rate, opts_.unit);
  }
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& [k, v] : values_) line += fmt::format(" {}={:.4g}", k, v);
  return line;
}

void Progress::maybe_draw(bool force) {
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_draw_).count();
  const double interval = tty_ ? opts_.redraw_interval_s : opts_.log_interval_s;
  if (!force && since < interval) return;
  std::unique_lock<std::mutex> lock(mu_, std::try_to_lock);
  if (!lock.owns_lock() && !force) return;  // another thread is drawing
  if (!lock.owns_lock()) lock.lock();
  last_draw_ = now;
  lock.unlock();
  const std::string line = status_line();
  if (tty_) {
    std::fprintf(stderr, "\r\033[2K%s", line.c_str());
    std::fflush(stderr);
  } else {
    spdlog::info("{}", line);
  }
}

void Progress::finish() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (finished_) return;
    finished_ = true;
  }
  maybe_draw(true);
  if (tty_) std::fputc('\n', stderr);
}

}  // namespace dul
