#include "safeprio/reports/ticks.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace safeprio::reports {
namespace {

// Widens a zero-width interval so that a constant series gets a sensible axis.
Interval widen_degenerate(Interval data) {
  if (data.hi > data.lo) return data;
  const double v = data.lo;
  const double half = v == 0.0 ? 1.0 : 0.1 * std::abs(v);
  return {v - half, v + half};
}

std::string trim_exponent_zeros(std::string s) {
  // "2.50e+06" → "2.5e6": scientific labels stay short.
  const auto e = s.find('e');
  if (e == std::string::npos) return s;
  std::string mant = s.substr(0, e);
  std::string expo = s.substr(e + 1);
  if (mant.find('.') != std::string::npos) {
    while (!mant.empty() && mant.back() == '0') mant.pop_back();
    if (!mant.empty() && mant.back() == '.') mant.pop_back();
  }
  bool negative = false;
  std::size_t i = 0;
  if (i < expo.size() && (expo[i] == '+' || expo[i] == '-')) negative = expo[i++] == '-';
  while (i + 1 < expo.size() && expo[i] == '0') ++i;
  return mant + "e" + (negative ? "-" : "") + expo.substr(i);
}

std::string with_minus(std::string s, bool unicode) {
  if (!unicode) return s;
  std::string out;
  for (char c : s) {
    if (c == '-') out += "\u2212";
    else out += c;
  }
  return out;
}

}  // namespace

double nice_step(double span, int target_intervals) {
  if (!(span > 0.0) || !std::isfinite(span)) throw std::invalid_argument("nice_step: span must be finite and > 0");
  const int target = std::max(1, target_intervals);
  const double raw = span / target;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * decade >= raw * (1.0 - 1e-9)) return m * decade;
  }
  return 10.0 * decade;
}

AxisTicks linear_ticks(Interval data, int target_intervals, bool expand_limits, bool unicode) {
  data = widen_degenerate(data);
  const double step = nice_step(data.hi - data.lo, target_intervals);
  AxisTicks t;
  // Snap with a relative tolerance so that 0.30000000000000004 counts as 0.3.
  const double eps = 1e-9;
  const double first = std::floor(data.lo / step + eps);
  const double last = std::ceil(data.hi / step - eps);
  if (expand_limits) {
    t.limits = {first * step, last * step};
  } else {
    t.limits = data;
  }
  for (double k = first; k <= last + 0.5; k += 1.0) {
    double v = k * step;
    if (std::abs(v) < step * 1e-9) v = 0.0;
    if (v < t.limits.lo - step * 1e-9 || v > t.limits.hi + step * 1e-9) continue;
    t.values.push_back(v);
  }
  for (double v : t.values) t.labels.push_back(format_tick(v, step, unicode));
  return t;
}

AxisTicks log_ticks(Interval data, int target_intervals, bool expand_limits, bool unicode) {
  if (!(data.lo > 0.0)) throw std::invalid_argument("log_ticks: the lower limit must be > 0");
  if (data.hi < data.lo) std::swap(data.lo, data.hi);
  double lo_e = std::log10(data.lo), hi_e = std::log10(data.hi);
  if (hi_e - lo_e < 1e-12) {  // constant series: one decade around it
    lo_e -= 0.5;
    hi_e += 0.5;
  }
  const double first = std::floor(lo_e + 1e-9), last = std::ceil(hi_e - 1e-9);
  AxisTicks t;
  if (expand_limits) {
    t.limits = {std::pow(10.0, first), std::pow(10.0, last)};
  } else {
    t.limits = {std::pow(10.0, lo_e), std::pow(10.0, hi_e)};
  }
  const int decades = static_cast<int>(std::lround(last - first));
  if (!expand_limits && std::floor(hi_e + 1e-9) - std::ceil(lo_e - 1e-9) < 1.0) {
    // Less than one whole decade visible: ticks at 1-2-5 steps keep labels.
    AxisTicks lin = linear_ticks({t.limits.lo, t.limits.hi}, target_intervals, false, unicode);
    for (std::size_t i = 0; i < lin.values.size(); ++i) {
      if (lin.values[i] > 0.0) {
        t.values.push_back(lin.values[i]);
        t.labels.push_back(lin.labels[i]);
      }
    }
    return t;
  }
  const int every = std::max(1, static_cast<int>(std::ceil(decades / static_cast<double>(std::max(1, target_intervals)))));
  for (int e = static_cast<int>(first); e <= static_cast<int>(last); ++e) {
    const double v = std::pow(10.0, e);
    if (v < t.limits.lo * (1 - 1e-9) || v > t.limits.hi * (1 + 1e-9)) continue;
    if (e % every == 0) {  // labelled decades at multiples of `every`: 10⁻⁴, 10⁻², 10⁰, …
      t.values.push_back(v);
      t.labels.push_back(format_power_of_ten(e, unicode));
    }
    if (every == 1) {
      for (int m = 2; m <= 9; ++m) {
        const double minor = m * v;
        if (minor >= t.limits.lo && minor <= t.limits.hi) t.minor.push_back(minor);
      }
    }
  }
  // Sub-decade ticks just below the first power of ten.
  if (every == 1) {
    const double below = std::pow(10.0, first - 1);
    for (int m = 2; m <= 9; ++m) {
      const double minor = m * below;
      if (minor >= t.limits.lo && minor <= t.limits.hi) t.minor.push_back(minor);
    }
    std::sort(t.minor.begin(), t.minor.end());
  }
  return t;
}

std::string format_tick(double value, double step, bool unicode) {
  if (!std::isfinite(value)) return "nan";
  if (std::abs(value) < std::abs(step) * 1e-9) value = 0.0;
  char buf[64];
  const double magnitude = std::max(std::abs(value), std::abs(step));
  if (magnitude >= 1e5 || (magnitude > 0 && std::abs(step) < 1e-4)) {
    // Significant digits the step needs relative to the value's magnitude.
    const int digits = value == 0.0 ? 0
                                    : std::clamp(static_cast<int>(std::floor(std::log10(std::abs(value)))) -
                                                     static_cast<int>(std::floor(std::log10(std::abs(step)) + 1e-9)),
                                                 0, 8);
    std::snprintf(buf, sizeof buf, "%.*e", digits, value);
    return with_minus(trim_exponent_zeros(buf), unicode);
  }
  const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(std::abs(step)) + 1e-9)));
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return with_minus(buf, unicode);
}

std::string format_power_of_ten(int exponent, bool unicode) {
  if (!unicode) return "1e" + std::to_string(exponent);
  static constexpr std::array<const char*, 10> kSuper{"\u2070", "\u00b9", "\u00b2", "\u00b3", "\u2074",
                                                      "\u2075", "\u2076", "\u2077", "\u2078", "\u2079"};
  std::string out = "10";
  if (exponent < 0) out += "\u207b";
  for (char c : std::to_string(std::abs(exponent))) out += kSuper[static_cast<std::size_t>(c - '0')];
  return out;
}

std::string format_number(double value) {
  if (std::isnan(value)) return "n/a";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", value);
  return buf;
}

}  // namespace safeprio::reports
