#include "stop_signal.h"

#include <csignal>
#include <cstdio>

namespace cleave::run {

namespace {

volatile std::sig_atomic_t g_stop = 0;

void onStopSignal(int signal) { g_stop = signal; }

}  // namespace

void installStopHandlers() {
  struct sigaction action {};
  action.sa_handler = onStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;  // the second signal takes the default action: the user insists
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int stopSignal() { return g_stop; }

const char* signalName(int signal) {
  if (signal == SIGINT) return "SIGINT";
  if (signal == SIGTERM) return "SIGTERM";
  static char other[32];
  std::snprintf(other, sizeof other, "signal %d", signal);
  return other;
}

}  // namespace cleave::run
