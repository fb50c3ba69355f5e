// SIGTERM and SIGINT as a request to stop a checkpointing run at its next step, with its checkpoint written there:
// a Slurm task at its time limit (SIGTERM, then SIGKILL after the cluster's KillWait), a sweep or compare stopped
// with SIGTERM or SIGINT (its pool sends its runs SIGTERM and waits for them: stop_poll below) or Ctrl-C (SIGINT to
// the foreground group) lose no step; the run exits with 128 + the signal's number, as a run killed by it would,
// and `--resume OUT` continues it. A signal that comes after the stroke has ended is taken once and the run ends
// normally. SIGKILL, and a pool that dies of it (its runs follow, PR_SET_PDEATHSIG), lose the work since the latest
// periodic checkpoint.
#pragma once

#include <atomic>
#include <csignal>
#include <functional>
#include <stdexcept>
#include <string>

namespace stalklab::app {

// While alive, SIGTERM and SIGINT set flag() to the signal's number instead of ending the process (a second one
// ends it: the handler is reset by the first, so a run that does not react still stops). The previous handlers
// come back at destruction. `active` false: nothing is installed and flag() stays 0 (programs that embed the
// commands and handle their own signals, the Python module).
class StopSignals {
 public:
  explicit StopSignals(bool active);
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  const std::atomic<int>* flag() const { return active_ ? &stop_requested() : nullptr; }
  static std::atomic<int>& stop_requested();

 private:
  bool active_ = false;
  struct sigaction old_term_ {}, old_int_ {};
};

// Thrown by the run engines' poll (stop_poll) once a stop signal came: the pool has stopped its runs with SIGTERM
// (each wrote its last checkpoint) and waited for them; the command exits with 128 + signal().
class StopRequested : public std::runtime_error {
 public:
  explicit StopRequested(int signal)
      : std::runtime_error(std::string("stopped by ") + (signal == SIGTERM ? "SIGTERM" : signal == SIGINT ? "SIGINT" : "a signal")),
        signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_ = 0;
};

// A run engine's poll hook (EngineOptions::poll) that throws StopRequested once `flag` holds a signal's number.
inline std::function<void()> stop_poll(const std::atomic<int>* flag) {
  return [flag] {
    if (const int s = flag->load(std::memory_order_relaxed)) throw StopRequested(s);
  };
}

}  // namespace stalklab::app
