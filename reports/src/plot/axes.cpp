// Axes: recording plot calls, and the statistics box plots need.
#include "safeprio/reports/figure.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace safeprio::reports {

Axes& Axes::title(std::string text) { title_ = std::move(text); return *this; }
Axes& Axes::xlabel(std::string text) { xlabel_ = std::move(text); return *this; }
Axes& Axes::ylabel(std::string text) { ylabel_ = std::move(text); return *this; }
Axes& Axes::xscale(Scale s) { x_scale_ = s; return *this; }
Axes& Axes::yscale(Scale s) { y_scale_ = s; return *this; }
Axes& Axes::equal_aspect(bool on) { equal_aspect_ = on; return *this; }
Axes& Axes::legend(LegendPlace place) { legend_ = place; return *this; }
Axes& Axes::include_y(double y) { y_include_.push_back(y); return *this; }

Axes& Axes::xlim(double lo, double hi) {
  if (!(hi > lo)) throw std::invalid_argument("Axes::xlim: expected lo < hi");
  x_lim_ = Interval{lo, hi};
  return *this;
}

Axes& Axes::ylim(double lo, double hi) {
  if (!(hi > lo)) throw std::invalid_argument("Axes::ylim: expected lo < hi");
  y_lim_ = Interval{lo, hi};
  return *this;
}

Axes& Axes::xticks(std::vector<double> positions, std::vector<std::string> labels) {
  if (positions.size() != labels.size()) throw std::invalid_argument("Axes::xticks: one label per position expected");
  x_categories_.emplace(std::move(positions), std::move(labels));
  return *this;
}

Axes& Axes::line(std::vector<double> xs, std::vector<double> ys, LineStyle style) {
  if (xs.size() != ys.size()) throw std::invalid_argument("Axes::line: xs and ys differ in length");
  items_.emplace_back(Line{std::move(xs), std::move(ys), std::move(style)});
  return *this;
}

Axes& Axes::markers(std::vector<double> xs, std::vector<double> ys, MarkerStyle style) {
  if (xs.size() != ys.size()) throw std::invalid_argument("Axes::markers: xs and ys differ in length");
  items_.emplace_back(Markers{std::move(xs), std::move(ys), std::move(style)});
  return *this;
}

Axes& Axes::band(std::vector<double> xs, std::vector<double> lo, std::vector<double> hi, Color color,
                 double opacity, std::string label) {
  if (xs.size() != lo.size() || xs.size() != hi.size()) {
    throw std::invalid_argument("Axes::band: xs, lo and hi differ in length");
  }
  items_.emplace_back(Band{std::move(xs), std::move(lo), std::move(hi), color, std::clamp(opacity, 0.0, 1.0),
                           std::move(label)});
  return *this;
}

Axes& Axes::hline(double y, LineStyle style) {
  items_.emplace_back(RefLine{true, y, std::move(style)});
  return *this;
}

Axes& Axes::vline(double x, LineStyle style) {
  items_.emplace_back(RefLine{false, x, std::move(style)});
  return *this;
}

Axes& Axes::boxplot(const std::vector<std::vector<double>>& groups, std::vector<std::string> names,
                    std::vector<Color> colors) {
  if (names.size() != groups.size()) throw std::invalid_argument("Axes::boxplot: one name per group expected");
  std::vector<double> positions;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const double x = static_cast<double>(i + 1);
    positions.push_back(x);
    const Color c = i < colors.size() ? colors[i] : series_color(i);
    BoxStats stats = box_stats(groups[i]);
    if (stats.n > 0) items_.emplace_back(Box{x, std::move(stats), c});
  }
  if (!x_lim_) x_lim_ = Interval{0.5, static_cast<double>(groups.size()) + 0.5};
  return xticks(std::move(positions), std::move(names));
}

Axes& Axes::polygon(std::vector<double> xs, std::vector<double> ys, Color fill, std::optional<Color> edge,
                    double opacity, std::string label) {
  if (xs.size() != ys.size()) throw std::invalid_argument("Axes::polygon: xs and ys differ in length");
  items_.emplace_back(Polygon{std::move(xs), std::move(ys), fill, edge, std::clamp(opacity, 0.0, 1.0),
                              std::move(label)});
  return *this;
}

Axes& Axes::text(double x, double y, std::string text, Color color) {
  items_.emplace_back(Text{x, y, std::move(text), color});
  return *this;
}

Axes& Axes::message(std::string text) {
  messages_.push_back(std::move(text));
  return *this;
}

Axes& Axes::text_panel(std::vector<std::string> lines) {
  text_panel_ = std::move(lines);
  return *this;
}

bool Axes::has_data() const {
  auto any_finite = [](const std::vector<double>& v) {
    return std::any_of(v.begin(), v.end(), [](double d) { return std::isfinite(d); });
  };
  for (const Item& item : items_) {
    if (const auto* l = std::get_if<Line>(&item); l && any_finite(l->ys)) return true;
    if (const auto* m = std::get_if<Markers>(&item); m && any_finite(m->ys)) return true;
    if (const auto* b = std::get_if<Band>(&item); b && any_finite(b->hi)) return true;
    if (std::holds_alternative<Box>(item) || std::holds_alternative<Polygon>(item)) return true;
  }
  return false;
}

double quantile_sorted(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = (static_cast<double>(sorted.size()) - 1.0) * std::clamp(p, 0.0, 1.0);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double frac = h - static_cast<double>(lo);
  // Infinite order statistics (worst-case stand-ins) must not turn into NaN.
  if (frac == 0.0 || sorted[lo] == sorted[hi]) return sorted[lo];
  if (std::isinf(sorted[lo]) || std::isinf(sorted[hi])) return std::isinf(sorted[hi]) ? sorted[hi] : sorted[lo];
  return sorted[lo] + frac * (sorted[hi] - sorted[lo]);
}

BoxStats box_stats(const std::vector<double>& values) {
  std::vector<double> v;
  v.reserve(values.size());
  for (double x : values) {
    if (std::isfinite(x)) v.push_back(x);
  }
  BoxStats s;
  s.n = v.size();
  if (v.empty()) {
    s.q1 = s.median = s.q3 = s.whisker_lo = s.whisker_hi = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  std::sort(v.begin(), v.end());
  s.q1 = quantile_sorted(v, 0.25);
  s.median = quantile_sorted(v, 0.5);
  s.q3 = quantile_sorted(v, 0.75);
  const double iqr = s.q3 - s.q1;
  const double lo_fence = s.q1 - 1.5 * iqr, hi_fence = s.q3 + 1.5 * iqr;
  s.whisker_lo = s.q1;
  s.whisker_hi = s.q3;
  for (double x : v) {
    if (x < lo_fence || x > hi_fence) {
      s.outliers.push_back(x);
    } else {
      s.whisker_lo = std::min(s.whisker_lo, x);
      s.whisker_hi = std::max(s.whisker_hi, x);
    }
  }
  return s;
}

double Mapping::x_px(double x) const {
  if (x_scale == Scale::kLog) {
    return left_px + (std::log10(x) - std::log10(this->x.lo)) / (std::log10(this->x.hi) - std::log10(this->x.lo)) * width_px;
  }
  return left_px + (x - this->x.lo) / (this->x.hi - this->x.lo) * width_px;
}

double Mapping::y_px(double y) const {
  if (y_scale == Scale::kLog) {
    return top_px + height_px -
           (std::log10(y) - std::log10(this->y.lo)) / (std::log10(this->y.hi) - std::log10(this->y.lo)) * height_px;
  }
  return top_px + height_px - (y - this->y.lo) / (this->y.hi - this->y.lo) * height_px;
}

bool Mapping::contains_px(double px, double py) const {
  return px >= left_px && px <= left_px + width_px && py >= top_px && py <= top_px + height_px;
}

}  // namespace safeprio::reports
