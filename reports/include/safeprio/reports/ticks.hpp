// Tick values and labels for plot axes.
#pragma once

#include <string>
#include <vector>

namespace safeprio::reports {

enum class Scale { kLinear, kLog };

/// Closed data interval; lo == hi is allowed (a constant series).
struct Interval {
  double lo = 0.0;
  double hi = 1.0;
};

/// Ticks of one axis: the axis limits they were chosen for, the major tick
/// values (inside the limits) with their labels, and unlabeled minor ticks.
struct AxisTicks {
  Interval limits;
  std::vector<double> values;
  std::vector<std::string> labels;
  std::vector<double> minor;
};

/// The "nice" step for dividing `span` into about `target_intervals` parts:
/// 1, 2 or 5 times a power of ten (the first such step giving at most the
/// target number of intervals). span > 0.
double nice_step(double span, int target_intervals);

/// Linear ticks for data in `data`. With `expand_limits` the limits grow to
/// the enclosing multiples of the step, so the first tick is ≤ data.lo and the
/// last ≥ data.hi (the labels always cover the data); otherwise the limits are
/// `data` and only ticks inside it are kept. A degenerate interval is widened
/// around its value first.
AxisTicks linear_ticks(Interval data, int target_intervals, bool expand_limits, bool unicode = false);

/// Log-scale ticks for data.lo > 0: powers of ten (every k-th decade when there
/// are many), limits expanded to whole decades when `expand_limits`; within
/// less than one decade it falls back to 1-2-5 steps. Minor ticks at 2..9 × 10^k.
AxisTicks log_ticks(Interval data, int target_intervals, bool expand_limits, bool unicode = false);

/// Label of a linear tick value given the step between ticks: as many decimals
/// as the step needs, scientific notation for very large or small magnitudes,
/// and never "-0". `unicode` uses the true minus sign U+2212.
std::string format_tick(double value, double step, bool unicode);

/// Label of 10^exponent: "10³" style with unicode, "1e3" otherwise.
std::string format_power_of_ten(int exponent, bool unicode);

/// Compact general-purpose number for report text (4 significant digits).
std::string format_number(double value);

}  // namespace safeprio::reports
