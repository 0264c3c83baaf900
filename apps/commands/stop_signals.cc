#include "commands/stop_signals.h"

#include <atomic>

namespace shellspace {
namespace cli {
namespace {

std::atomic<int> received{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free flag");

void OnSignal(int signal) { received.store(signal); }

}  // namespace

StopOnSignals::StopOnSignals() {
  received.store(0);
  struct sigaction action = {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  // SA_RESETHAND: the handler runs once; the next signal takes the default action.
  action.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &action, &previous_int_);
  sigaction(SIGTERM, &action, &previous_term_);
}

StopOnSignals::~StopOnSignals() {
  sigaction(SIGINT, &previous_int_, nullptr);
  sigaction(SIGTERM, &previous_term_, nullptr);
}

bool StopOnSignals::Requested() { return received.load() != 0; }

}  // namespace cli
}  // namespace shellspace
