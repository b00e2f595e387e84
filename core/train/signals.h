// SIGINT / SIGTERM during training: the handler only records the request; the loop finishes
// its step, writes a checkpoint and exits 0. A second signal leaves the default action in place.
#pragma once

namespace dul {

void install_stop_handlers();
bool stop_requested();
int stop_signal();  // the signal received, 0 if none
void clear_stop_request();

}  // namespace dul
