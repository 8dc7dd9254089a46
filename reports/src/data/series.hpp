// Time-series helpers shared by the figure builders.
#pragma once

#include "safeprio/reports/csv.hpp"


#include <limits>
#include <string>
#include <vector>

namespace safeprio::reports::series {

/// Names X from columns named <prefix>X<suffix>, in file order.
std::vector<std::string> names_between(const CsvTable& table, const std::string& prefix, const std::string& suffix = {});

/// Values of `column` at `rows`.
std::vector<double> pick(const std::vector<double>& column, const std::vector<std::size_t>& rows);

/// Rows of log.csv that belong to repetition `rep` (all rows without a rep column).
std::vector<std::size_t> rows_of_rep(const CsvTable& log, int rep);
/// Distinct repetition numbers in log.csv, ascending ({0} without a rep column).
std::vector<int> reps_in(const CsvTable& log);

/// y of the last sample with x ≤ g for each grid point (NaN before the first);
/// xs ascending. A best-so-far curve is a step function, so no interpolation.
std::vector<double> step_at(const std::vector<double>& xs, const std::vector<double>& ys, const std::vector<double>& grid);

/// n points evenly spaced on [lo, hi].
std::vector<double> linspace(double lo, double hi, std::size_t n);

struct Quartiles {
  std::vector<double> q1, median, q3;
};
/// Per-column quartiles over the curves (all the same length). NaN entries
/// are replaced by `missing` (NaN = left out; ±inf = counted as the worst
/// possible value, e.g. a repetition that has no feasible point yet); a
/// quartile that lands on an infinite value is infinite and is not drawn.
Quartiles quartiles_across(const std::vector<std::vector<double>>& curves,
                           double missing = std::numeric_limits<double>::quiet_NaN());

/// Finite min / max of v; NaN when none.
double finite_min(const std::vector<double>& v);
double finite_max(const std::vector<double>& v);

}  // namespace safeprio::reports::series
