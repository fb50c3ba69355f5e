#include "apps/stop_signals.h"

namespace stalklab::app {
namespace {

static_assert(std::atomic<int>::is_always_lock_free, "the signal handler stores into a lock-free atomic");

extern "C" void on_stop_signal(int sig) { StopSignals::stop_requested().store(sig, std::memory_order_relaxed); }

}  // namespace

std::atomic<int>& StopSignals::stop_requested() {
  static std::atomic<int> flag{0};
  return flag;
}

StopSignals::StopSignals(bool active) : active_(active) {
  if (!active_) return;
  stop_requested().store(0, std::memory_order_relaxed);
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // a second signal takes the default action
  sigaction(SIGTERM, &sa, &old_term_);
  sigaction(SIGINT, &sa, &old_int_);
}

StopSignals::~StopSignals() {
  if (!active_) return;
  sigaction(SIGTERM, &old_term_, nullptr);
  sigaction(SIGINT, &old_int_, nullptr);
}

}  // namespace stalklab::app
