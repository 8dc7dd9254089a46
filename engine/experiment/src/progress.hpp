// The progress line on a terminal while an experiment runs:
// "evals 230/400 (1/4 reps done)  best feasible 1.234  rep 2: sigma 0.12 violated 0  ...  ETA 12 s".
// Thread-safe: repetitions report from their own threads.
#pragma once

#include <chrono>
#include <iosfwd>
#include <limits>
#include <mutex>
#include <vector>

namespace safeprio::engine {

class ProgressLine {
 public:
  using Clock = std::chrono::steady_clock;

  /// Writes to `stream` (nullptr: nothing at all); `total` evaluations over
  /// `repetitions`; the ETA counts from `started`.
  ProgressLine(std::ostream* stream, long total, int repetitions, Clock::time_point started);

  /// A repetition restored from a checkpoint (its evaluations are not this session's).
  void restored(int rep, long evaluations, double best_feasible, bool finished);
  void started(int rep);
  /// After an iteration of `rep`; redraws at most every 200 ms. `violated`
  /// counts the constraints the iteration's last candidate violates.
  void iteration(int rep, long evaluations, double best_feasible, double sigma, int violated);
  void stopped(int rep, bool finished);
  /// Draws the line a last time and ends it.
  void finish();

 private:
  // A repetition's figures, copied at its iteration boundaries.
  struct Repetition {
    bool running = false;
    bool finished = false;
    long evaluations = 0;
    double best_feasible = -std::numeric_limits<double>::infinity();
    double sigma = std::numeric_limits<double>::quiet_NaN();
    int violated = 0;  ///< of the last candidate
  };
  void draw_locked(bool force);

  std::ostream* const stream_;
  const long total_;
  const Clock::time_point started_;
  std::mutex mutex_;
  std::vector<Repetition> reps_;
  long evaluations_at_start_ = 0;
  Clock::time_point last_drawn_{};
};

}  // namespace safeprio::engine
