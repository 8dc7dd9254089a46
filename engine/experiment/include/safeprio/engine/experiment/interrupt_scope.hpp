// Ctrl-C and SIGTERM as a request to stop a run cleanly
// (ExperimentOptions::interrupt): the run checkpoints at the next iteration
// boundary and can be resumed.
#pragma once

#include <atomic>
#include <csignal>

namespace safeprio::engine {

/// While it lives, the first SIGINT or SIGTERM stores its number (received())
/// instead of ending the process; SA_RESETHAND makes a second one end the
/// process at once. Restores the previous handlers when destroyed. One at a
/// time per process (the handler may only touch one lock-free atomic);
/// constructing a second throws std::logic_error.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

  /// 0 until a signal arrives, then its number.
  const std::atomic<int>& received() const;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

}  // namespace safeprio::engine
