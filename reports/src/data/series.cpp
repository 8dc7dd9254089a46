#include "data/series.hpp"

#include "safeprio/reports/figure.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

namespace safeprio::reports::series {

std::vector<std::string> names_between(const CsvTable& table, const std::string& prefix, const std::string& suffix) {
  std::vector<std::string> out;
  for (const auto& h : table.header()) {
    if (h.size() <= prefix.size() + suffix.size() || h.rfind(prefix, 0) != 0) continue;
    if (!suffix.empty() && h.compare(h.size() - suffix.size(), suffix.size(), suffix) != 0) continue;
    out.push_back(h.substr(prefix.size(), h.size() - prefix.size() - suffix.size()));
  }
  return out;
}

std::vector<double> pick(const std::vector<double>& column, const std::vector<std::size_t>& rows) {
  std::vector<double> out;
  out.reserve(rows.size());
  for (auto r : rows) out.push_back(column[r]);
  return out;
}

std::vector<std::size_t> rows_of_rep(const CsvTable& log, int rep) {
  std::vector<std::size_t> rows;
  const bool has_rep = log.has("rep");
  for (std::size_t i = 0; i < log.rows(); ++i) {
    if (!has_rep || static_cast<int>(std::lround(log.column("rep")[i])) == rep) rows.push_back(i);
  }
  return rows;
}

std::vector<int> reps_in(const CsvTable& log) {
  if (!log.has("rep")) return {0};
  std::set<int> reps;
  for (double v : log.column("rep")) {
    if (std::isfinite(v)) reps.insert(static_cast<int>(std::lround(v)));
  }
  return {reps.begin(), reps.end()};
}

std::vector<double> step_at(const std::vector<double>& xs, const std::vector<double>& ys, const std::vector<double>& grid) {
  std::vector<double> out(grid.size(), std::numeric_limits<double>::quiet_NaN());
  std::size_t k = 0;
  double last = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t g = 0; g < grid.size(); ++g) {
    while (k < xs.size() && xs[k] <= grid[g]) {
      if (std::isfinite(ys[k])) last = ys[k];
      ++k;
    }
    out[g] = last;
  }
  return out;
}

std::vector<double> linspace(double lo, double hi, std::size_t n) {
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = n == 1 ? lo : lo + (hi - lo) * static_cast<double>(i) / (n - 1.0);
  return out;
}

Quartiles quartiles_across(const std::vector<std::vector<double>>& curves, double missing) {
  Quartiles q;
  if (curves.empty()) return q;
  const std::size_t n = curves.front().size();
  std::vector<double> column;
  for (std::size_t i = 0; i < n; ++i) {
    column.clear();
    for (const auto& c : curves) {
      const double v = i < c.size() && !std::isnan(c[i]) ? c[i] : missing;
      if (!std::isnan(v)) column.push_back(v);
    }
    std::sort(column.begin(), column.end());
    q.q1.push_back(quantile_sorted(column, 0.25));
    q.median.push_back(quantile_sorted(column, 0.5));
    q.q3.push_back(quantile_sorted(column, 0.75));
  }
  return q;
}

double finite_min(const std::vector<double>& v) {
  double m = std::numeric_limits<double>::infinity();
  for (double x : v) {
    if (std::isfinite(x)) m = std::min(m, x);
  }
  return std::isfinite(m) ? m : std::numeric_limits<double>::quiet_NaN();
}

double finite_max(const std::vector<double>& v) {
  double m = -std::numeric_limits<double>::infinity();
  for (double x : v) {
    if (std::isfinite(x)) m = std::max(m, x);
  }
  return std::isfinite(m) ? m : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace safeprio::reports::series
