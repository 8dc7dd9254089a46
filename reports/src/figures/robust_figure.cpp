// The best solution over its K rollouts (robust runs, docs/ROBUSTNESS.md):
// robustness.png from robust_rollouts.csv and result.json's
// robustness.best_rollouts, and the K end effector paths of paths.png.
#include "figures/run_panels.hpp"

#include "data/series.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

namespace safeprio::reports {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Row indices of each rollout k = 0 … K−1 in robust_rollouts.csv.
std::vector<std::vector<std::size_t>> rows_by_rollout(const CsvTable& t) {
  std::vector<std::vector<std::size_t>> rows;
  const auto& k = t.column("rollout");
  for (std::size_t r = 0; r < k.size(); ++r) {
    if (!(k[r] >= 0) || k[r] > 1e6 || k[r] != std::floor(k[r]))
      throw InputError(t.source() + ": row " + std::to_string(r + 2) + ": rollout " + format_number(k[r]) +
                       ", expected an index 0, 1, …");
    const auto index = static_cast<std::size_t>(k[r]);
    if (rows.size() <= index) rows.resize(index + 1);
    rows[index].push_back(r);
  }
  return rows;
}

// A quantity per row of the table (NaN when it cannot be computed there).
using RowValue = std::function<double(std::size_t row)>;

struct Quantity {
  std::string title, ylabel, number;  ///< panel title, y label, name in report.md
  RowValue value;
  double limit = kNaN;                ///< a reference line (0 for margins)
};

// 1 − max_j |x_j| / scale_j over the joints with a scale (NaN without any):
// 0 at a limit, negative beyond it.
RowValue ratio_margin(const CsvTable& t, const RunData& run, const std::string& prefix,
                      const std::function<double(const JointInfo&, double)>& ratio) {
  std::vector<std::pair<const std::vector<double>*, const JointInfo*>> joints;
  if (run.result) {
    for (const auto& j : run.result->joints)
      if (t.has(prefix + j.name) && std::isfinite(ratio(j, 0.0))) joints.emplace_back(&t.column(prefix + j.name), &j);
  }
  if (joints.empty()) return nullptr;
  return [joints, ratio](std::size_t row) {
    double worst = kNaN;
    for (const auto& [column, info] : joints) {
      const double r = ratio(*info, (*column)[row]);
      if (std::isnan(r)) return kNaN;
      worst = std::isnan(worst) ? r : std::max(worst, r);
    }
    return 1.0 - worst;
  };
}

std::vector<Quantity> quantities(const CsvTable& t, const RunData& run) {
  std::vector<Quantity> out;
  for (const auto& task : series::names_between(t, "err_")) {
    const auto* e = &t.column("err_" + task);
    out.push_back({"Task error: " + task, "error norm ‖e‖ (m or rad)", "error of " + task,
                   [e](std::size_t row) { return (*e)[row]; }, kNaN});
  }
  const auto position = [](const JointInfo& j, double q) {
    if (!std::isfinite(j.lower_rad) || !std::isfinite(j.upper_rad) || !(j.upper_rad > j.lower_rad)) return kNaN;
    return std::abs(2.0 * (q - j.lower_rad) / (j.upper_rad - j.lower_rad) - 1.0);
  };
  const auto velocity = [](const JointInfo& j, double qd) { return j.velocity_rad_s > 0 ? std::abs(qd) / j.velocity_rad_s : kNaN; };
  const auto torque = [](const JointInfo& j, double u) { return j.effort_Nm > 0 ? std::abs(u) / j.effort_Nm : kNaN; };
  out.push_back({"Joint-limit margin: 1 − max_j |normalized q_j|", "margin (0 = at a limit)", "joint-limit margin",
                 ratio_margin(t, run, "q_", position), 0.0});
  out.push_back({"Velocity margin: 1 − max_j |q̇_j| / q̇_max", "margin (0 = at the limit)", "velocity margin",
                 ratio_margin(t, run, "qd_", velocity), 0.0});
  out.push_back({"Torque margin: 1 − max_j |u_j| / u_max", "margin (0 = at the limit)", "torque margin",
                 ratio_margin(t, run, "u_", torque), 0.0});
  std::vector<const std::vector<double>*> distances;
  for (const auto& pair : series::names_between(t, "dist_")) distances.push_back(&t.column("dist_" + pair));
  const double clearance = run.result ? run.result->clearance_m : 0.0;
  RowValue distance;
  if (!distances.empty()) {
    distance = [distances, clearance](std::size_t row) {
      double closest = kNaN;
      for (const auto* d : distances) closest = std::isnan(closest) ? (*d)[row] : std::min(closest, (*d)[row]);
      return closest - clearance;
    };
  }
  out.push_back({"Distance margin: min distance − clearance", "margin (m, 0 = at the clearance)", "distance margin",
                 distance, 0.0});
  return out;
}

// One panel: per sample the min–max band and the interquartile band of the
// quantity over the rollouts that reached it, the nominal rollout as a line.
void band_panel(Axes& ax, const Quantity& q, const CsvTable& t, const std::vector<std::vector<std::size_t>>& rows,
                panels::Numbers& numbers) {
  ax.title(q.title).xlabel("time t (s)").ylabel(q.ylabel);
  if (!q.value) {
    ax.message(t.source() + ": no columns (or no limits in result.json) for the " + q.number);
    return;
  }
  std::size_t longest = 0;
  for (std::size_t k = 1; k < rows.size(); ++k)
    if (rows[k].size() > rows[longest].size()) longest = k;
  const auto& time_column = t.column("t");
  std::vector<double> time, lo, hi, q1, q3, nominal;
  double worst = kNaN;
  int worst_k = -1;
  for (std::size_t i = 0; i < rows[longest].size(); ++i) {
    time.push_back(time_column[rows[longest][i]]);
    std::vector<double> at;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      if (i >= rows[k].size()) continue;
      const double v = q.value(rows[k][i]);
      if (!std::isfinite(v)) continue;
      at.push_back(v);
      // Margins: the smallest is the worst; errors: the largest.
      const bool worse = std::isnan(worst) || (std::isfinite(q.limit) ? v < worst : v > worst);
      if (worse) {
        worst = v;
        worst_k = static_cast<int>(k);
      }
    }
    std::sort(at.begin(), at.end());
    lo.push_back(at.empty() ? kNaN : at.front());
    hi.push_back(at.empty() ? kNaN : at.back());
    q1.push_back(at.empty() ? kNaN : quantile_sorted(at, 0.25));
    q3.push_back(at.empty() ? kNaN : quantile_sorted(at, 0.75));
    nominal.push_back(!rows.empty() && i < rows[0].size() ? q.value(rows[0][i]) : kNaN);
  }
  const std::string k_text = std::to_string(rows.size());
  ax.band(time, lo, hi, colors::kSkyBlue, 0.25, "min–max over the " + k_text + " rollouts");
  ax.band(time, q1, q3, colors::kBlue, 0.30, "interquartile range");
  ax.line(time, nominal, {colors::kBlack, 2.2, false, "nominal rollout (k = 0)"});
  if (std::isfinite(q.limit)) {
    ax.hline(q.limit, {colors::kVermillion, 1.5, true, "limit"});
    if (std::isfinite(worst))
      numbers.emplace_back("worst " + q.number + " over the " + k_text + " rollouts",
                           format_number(worst) + " (rollout " + std::to_string(worst_k) + ")");
  } else {
    ax.include_y(0.0);
    if (std::isfinite(worst))
      numbers.emplace_back("largest " + q.number + " over the " + k_text + " rollouts",
                           format_number(worst) + " (rollout " + std::to_string(worst_k) + ")");
  }
}

// φ_k of every rollout, the nominal one marked, with the aggregate the optimizer ranked by.
void fitness_panel(Axes& ax, const RunData& run, panels::Numbers& numbers) {
  ax.title("Fitness of the best solution per rollout").xlabel("rollout k (0 = nominal)").ylabel("fitness φ_k");
  if (!run.result || run.result->best_rollouts.empty()) {
    ax.message(run.result ? "result.json: no robustness.best_rollouts" : run.result_error);
    return;
  }
  const auto& r = *run.result;
  std::vector<double> k, phi, bad_k, bad_phi;
  for (const auto& b : r.best_rollouts) {
    (b.violations > 0 ? bad_k : k).push_back(b.rollout);
    (b.violations > 0 ? bad_phi : phi).push_back(b.fitness);
  }
  ax.markers(k, phi, {colors::kBlue, Marker::kCircle, 10.0, true, "rollout without violations"});
  if (!bad_k.empty()) ax.markers(bad_k, bad_phi, {colors::kVermillion, Marker::kCross, 12.0, true, "rollout with violations"});
  const auto& nominal = r.best_rollouts.front();
  ax.markers({static_cast<double>(nominal.rollout)}, {nominal.fitness},
             {colors::kBlack, Marker::kDiamond, 14.0, false, "nominal rollout"});
  if (std::isfinite(r.robust_aggregate_fitness)) {
    ax.hline(r.robust_aggregate_fitness, {colors::kBluishGreen, 2.0, true, "aggregate (" + r.robust_fitness + ")"});
    numbers.emplace_back("aggregate fitness (" + r.robust_fitness + ")", format_number(r.robust_aggregate_fitness));
  }
  std::vector<double> all;
  long violated = 0;
  for (const auto& b : r.best_rollouts) {
    if (std::isfinite(b.fitness)) all.push_back(b.fitness);
    violated += b.violations > 0 ? 1 : 0;
  }
  std::sort(all.begin(), all.end());
  if (!all.empty())
    numbers.emplace_back("fitness over the " + std::to_string(r.best_rollouts.size()) + " rollouts: min / median / max",
                         format_number(all.front()) + " / " + format_number(quantile_sorted(all, 0.5)) + " / " +
                             format_number(all.back()));
  numbers.emplace_back("rollouts with a violated constraint",
                       std::to_string(violated) + " of " + std::to_string(r.best_rollouts.size()));
}

}  // namespace

bool robust_figures_apply(const RunData& run) { return run.robust.has_value() || !run.robust_error.empty(); }

ReportFigure robustness_figure(const RunData& run) {
  std::vector<Quantity> qs;
  std::vector<std::vector<std::size_t>> rows;
  std::string problem;
  if (run.robust) {
    try {
      if (!run.robust->has("t")) throw InputError(run.robust->source() + ": no time column 't'");
      rows = rows_by_rollout(*run.robust);
      qs = quantities(*run.robust, run);
    } catch (const InputError& e) {
      problem = e.what();
    }
  } else {
    problem = run.robust_error;
  }
  const int panels_count = 1 + static_cast<int>(qs.size());
  const int rows_count = (panels_count + 1) / 2;
  const std::string k_text = rows.empty() ? std::string("K") : std::to_string(rows.size());
  ReportFigure f{"robustness.png",
                 "The best solution over its " + k_text +
                     " training rollouts (rollout 0 the nominal robot, the others perturbed as the scenario's "
                     "robustness section says): fitness per rollout, and per time step the min–max and "
                     "interquartile bands over the rollouts of every task error and of the joint-limit, velocity, "
                     "torque and distance margins (0 = at the limit or the clearance), the nominal rollout as a black line "
                     "(data: robust_rollouts.csv).",
                 Figure(FigureOptions::grid(1300, 90 + 300 * rows_count, rows_count, 2)), {}, {}};
  f.figure.title(run.result ? "Robustness — " + run.result->scenario + ", " + k_text + " rollouts of the best"
                            : "Robustness — " + run.dir.filename().string());
  fitness_panel(f.figure.axes(0), run, f.numbers);
  if (!problem.empty()) {
    f.figure.at(0, 1).message(problem);
    f.problems.push_back(problem);
  }
  for (std::size_t i = 0; i < qs.size(); ++i) band_panel(f.figure.axes(static_cast<int>(i) + 1), qs[i], *run.robust, rows, f.numbers);
  if (panels_count % 2 == 1 && panels_count > 1) f.figure.hide(rows_count - 1, 1);
  if (!run.result) f.problems.push_back(run.result_error);
  return f;
}

namespace panels {

void robust_paths(Axes& ax, const RunData& run, const View& view, bool quote, Numbers& numbers) {
  if (!run.robust || !run.robust->has("rollout")) return;
  const auto frames = frame_names(run);
  if (frames.empty()) return;
  const std::string base = "pos_" + frames.front() + "_";
  const CsvTable& t = *run.robust;
  if (!t.has(base + "x") || !t.has(base + "y") || !t.has(base + "z")) return;
  std::vector<std::vector<std::size_t>> rows;
  try {
    rows = rows_by_rollout(t);
  } catch (const InputError&) {
    return;  // robustness.png names the problem
  }
  const auto& x = t.column(base + "x");
  const auto& y = t.column(base + "y");
  const auto& z = t.column(base + "z");
  double spread = 0;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    std::vector<double> u, v;
    for (std::size_t r : rows[k]) {
      const Eigen::Vector2d p = view.project({x[r], y[r], z[r]});
      u.push_back(p.x());
      v.push_back(p.y());
    }
    ax.line(u, v, {lighten(series_color(0), 0.55), 1.2, false,
                   k == 1 ? frames.front() + ", " + std::to_string(rows.size() - 1) + " perturbed rollouts" : ""});
    if (!rows[k].empty() && !rows[0].empty()) {
      const std::size_t a = rows[k].back(), b = rows[0].back();
      spread = std::max(spread, std::hypot(x[a] - x[b], y[a] - y[b], z[a] - z[b]));
    }
  }
  if (quote)
    numbers.emplace_back("largest end distance of a perturbed " + frames.front() + " path from the nominal one",
                         format_number(spread) + " m");
}

}  // namespace panels
}  // namespace safeprio::reports
