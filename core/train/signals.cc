#include "core/train/signals.h"

#include <atomic>
#include <csignal>

namespace dul {

namespace {
std::atomic<int> g_signal{0};  // lock-free, so safe in the handler, and read by worker threads
static_assert(std::atomic<int>::is_always_lock_free);
std::atomic<int> g_training{0};

void on_signal(int sig) {
  g_signal = sig;
  std::signal(sig, SIG_DFL);  // a second one ends the process the usual way
}
}  // namespace

void install_stop_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

bool stop_requested() { return g_signal != 0; }
int stop_signal() { return g_signal; }
void clear_stop_request() { g_signal = 0; }

void throw_if_stopped(const std::string& what) {
  const int sig = g_signal.load();
  if (sig == 0 || g_training.load() > 0) return;
  throw Stopped(sig, what + ": stopped by signal " + std::to_string(sig) +
                         "; what is finished is kept, run the same command again to resume");
}

TrainingStopScope::TrainingStopScope() { ++g_training; }
TrainingStopScope::~TrainingStopScope() { --g_training; }

}  // namespace dul
