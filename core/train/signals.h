// SIGINT / SIGTERM: the handler only records the request. A training loop finishes its step,
// writes a checkpoint and returns "stopped"; everywhere else the long commands poll
// throw_if_stopped() between units of work (an image, a place, a batch, a stage), which throws
// Stopped, and the command exits 128+N with what it finished kept. A second signal leaves the
// default action in place.
#pragma once

#include <string>

#include "core/error.h"

namespace dul {

// A command stopped by signal `signal` between two units of work; the CLI exits 128+signal.
struct Stopped : Error {
  Stopped(int sig, const std::string& message) : Error(message), signal(sig) {}
  int signal;
};

void install_stop_handlers();
bool stop_requested();
int stop_signal();  // the signal received, 0 if none
void clear_stop_request();

// Throws Stopped naming `what` when a signal came, except inside a training loop (which stops
// at its own step boundary and checkpoints first).
void throw_if_stopped(const std::string& what);

// While one lives, throw_if_stopped leaves the stop to the training loop.
class TrainingStopScope {
 public:
  TrainingStopScope();
  ~TrainingStopScope();
  TrainingStopScope(const TrainingStopScope&) = delete;
  TrainingStopScope& operator=(const TrainingStopScope&) = delete;
};

}  // namespace dul
