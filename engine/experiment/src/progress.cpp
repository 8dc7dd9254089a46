#include "progress.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <string>

namespace safeprio::engine {

ProgressLine::ProgressLine(std::ostream* stream, long total, int repetitions, Clock::time_point started)
    : stream_(stream), total_(total), started_(started), reps_(static_cast<std::size_t>(repetitions)) {}

void ProgressLine::restored(int rep, long evaluations, double best_feasible, bool finished) {
  std::lock_guard lock(mutex_);
  auto& r = reps_[static_cast<std::size_t>(rep)];
  r.evaluations = evaluations;
  r.best_feasible = best_feasible;
  r.finished = finished;
  evaluations_at_start_ += evaluations;
}

void ProgressLine::started(int rep) {
  std::lock_guard lock(mutex_);
  reps_[static_cast<std::size_t>(rep)].running = true;
}

void ProgressLine::iteration(int rep, long evaluations, double best_feasible, double sigma, int violated) {
  std::lock_guard lock(mutex_);
  auto& r = reps_[static_cast<std::size_t>(rep)];
  r.evaluations = evaluations;
  r.best_feasible = best_feasible;
  r.sigma = sigma;
  r.violated = violated;
  draw_locked(false);
}

void ProgressLine::stopped(int rep, bool finished) {
  std::lock_guard lock(mutex_);
  auto& r = reps_[static_cast<std::size_t>(rep)];
  r.running = false;
  r.finished = finished;
}

void ProgressLine::finish() {
  if (!stream_) return;
  std::lock_guard lock(mutex_);
  draw_locked(true);
  *stream_ << '\n';
}

void ProgressLine::draw_locked(bool force) {
  if (!stream_) return;
  const auto now = Clock::now();
  if (!force && now - last_drawn_ < std::chrono::milliseconds(200)) return;
  last_drawn_ = now;
  long evaluations = 0;
  double best_feasible = -std::numeric_limits<double>::infinity();
  int done = 0;
  for (const auto& r : reps_) {
    evaluations += r.evaluations;
    best_feasible = std::max(best_feasible, r.best_feasible);
    done += r.finished ? 1 : 0;
  }
  std::ostringstream line;
  line << std::setprecision(6) << "\revals " << evaluations << "/" << total_ << " (" << done << "/" << reps_.size()
       << " reps done)  best feasible "
       << (std::isfinite(best_feasible) ? std::to_string(best_feasible) : std::string("none"));
  int shown = 0;
  for (std::size_t i = 0; i < reps_.size(); ++i) {
    if (!reps_[i].running) continue;
    if (++shown > 4) {
      line << "  ...";
      break;
    }
    line << "  rep " << i + 1 << ": sigma ";
    if (std::isnan(reps_[i].sigma))
      line << '-';  // no iteration yet, or a method without one
    else
      line << reps_[i].sigma;
    line << " violated " << reps_[i].violated;
  }
  const double session = static_cast<double>(evaluations - evaluations_at_start_);
  const double left = static_cast<double>(std::max(0L, total_ - evaluations));
  const double elapsed_s = std::chrono::duration<double>(now - started_).count();
  line << "  ETA " << std::lround(session > 0 ? elapsed_s * left / session : 0.0) << " s   ";
  *stream_ << line.str() << std::flush;
}

}  // namespace safeprio::engine
