// A progress bar with rate, ETA and live values (loss terms), drawn on stderr when it is a
// terminal; otherwise a log line every `log_interval_s` seconds and one at the end, so CI logs
// and redirected runs stay readable. Thread-safe: workers may call advance() concurrently.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace dul {

// A DUL_PROGRESS other than 0 or 1 is a ConfigError naming it (the CLI calls this first).
void check_progress_env();

struct ProgressOptions {
  double log_interval_s = 10.0;  // non-terminal mode: seconds between log lines
  double redraw_interval_s = 0.1;
  int bar_width = 24;
  std::string unit = "it";
  // -1: decide from isatty(stderr) and DUL_PROGRESS (0 = log lines, 1 = bar); 0/1 force.
  int terminal = -1;
};

class Progress {
 public:
  Progress(std::string label, int64_t total, ProgressOptions opts = {});
  ~Progress();  // finishes if not done yet
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(int64_t n = 1);
  // Values shown after the counters, e.g. {{"loss", 0.41}, {"swt", 0.02}}.
  void set_values(std::vector<std::pair<std::string, double>> values);
  void set_total(int64_t total);
  void finish();

  int64_t done() const { return done_.load(); }
  // The text of the current status line (for tests and log lines).
  std::string status_line() const;

 private:
  void maybe_draw(bool force);

  std::string label_;
  std::atomic<int64_t> total_;
  std::atomic<int64_t> done_{0};
  ProgressOptions opts_;
  bool tty_ = false;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
  mutable std::mutex mu_;
  std::vector<std::pair<std::string, double>> values_;
};

// "1:02:03" / "02:03".
std::string format_duration(double seconds);

}  // namespace dul
