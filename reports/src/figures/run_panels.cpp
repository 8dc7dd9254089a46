#include "figures/run_panels.hpp"

#include "data/series.hpp"

#include "safeprio/engine/model/planar_hull.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace safeprio::reports::panels {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const CsvTable* rollout_or_message(Axes& ax, const RunData& run) {
  if (run.rollout) return &*run.rollout;
  ax.message(run.rollout_error.empty() ? "best_rollout.csv: missing" : run.rollout_error);
  return nullptr;
}

const CsvTable* log_or_message(Axes& ax, const RunData& run) {
  if (run.log) return &*run.log;
  ax.message(run.log_error.empty() ? "log.csv: missing" : run.log_error);
  return nullptr;
}

struct TimedRollout {
  const CsvTable* table = nullptr;  ///< null when the panel cannot be drawn
  const std::vector<double>* time = nullptr;
};

// best_rollout.csv with its time column, or a message naming what is missing.
TimedRollout rollout_with_time(Axes& ax, const RunData& run) {
  const CsvTable* t = rollout_or_message(ax, run);
  if (!t) return {};
  if (!t->has("t")) {
    ax.message(t->source() + ": no time column 't'");
    return {};
  }
  return {t, &t->column("t")};
}

const JointInfo* joint_info(const RunData& run, const std::string& name) {
  if (!run.result) return nullptr;
  for (const auto& j : run.result->joints) {
    if (j.name == name) return &j;
  }
  return nullptr;
}

LineStyle series_style(std::size_t i, std::string label, double width = 2.0) {
  return {series_color(i), width, series_dashed(i), std::move(label)};
}

double abs_max(const std::vector<double>& v) {
  double m = kNaN;
  for (double x : v) {
    if (std::isfinite(x)) m = std::isnan(m) ? std::abs(x) : std::max(m, std::abs(x));
  }
  return m;
}

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return format_number(v);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  // A value that rounds to zero prints without a sign ("0.000", not "-0.000").
  std::string text(buf);
  if (text.front() == '-' && text.find_first_not_of("-0.") == std::string::npos) text.erase(0, 1);
  return text;
}

void add_no_columns_message(Axes& ax, const CsvTable& t, const std::string& what) {
  ax.message(t.source() + ": no " + what + " columns");
}

// Curves of one log column over evaluations, one per repetition, on a common grid.
struct RepCurves {
  std::vector<double> grid;
  std::vector<std::vector<double>> curves;
  std::vector<int> reps;
};

RepCurves curves_over_evaluations(const CsvTable& log, const std::string& column) {
  RepCurves rc;
  const auto& evals = log.column("evaluations");
  rc.reps = series::reps_in(log);
  const double hi = series::finite_max(evals);
  const double lo = std::min(0.0, series::finite_min(evals));
  rc.grid = series::linspace(lo, std::isfinite(hi) && hi > lo ? hi : lo + 1.0, 240);
  for (int rep : rc.reps) {
    const auto rows = series::rows_of_rep(log, rep);
    rc.curves.push_back(series::step_at(series::pick(evals, rows), series::pick(log.column(column), rows), rc.grid));
  }
  return rc;
}

// Median line and interquartile band of repetition curves (single curve: just the line).
void median_band(Axes& ax, const RepCurves& rc, Color color, const std::string& what, Numbers& numbers,
                 const std::string& number_name, double missing = std::numeric_limits<double>::quiet_NaN()) {
  const auto q = series::quartiles_across(rc.curves, missing);
  if (rc.curves.size() > 1) {
    for (const auto& c : rc.curves) ax.line(rc.grid, c, {lighten(color, 0.65), 1.0, false, {}});
    ax.band(rc.grid, q.q1, q.q3, color, 0.28, "interquartile range");
    ax.line(rc.grid, q.median, {color, 2.5, false, "median of " + std::to_string(rc.curves.size()) + " repetitions"});
  } else {
    ax.line(rc.grid, q.median, {color, 2.5, false, what + " (1 repetition)"});
  }
  if (!q.median.empty()) {
    numbers.emplace_back(number_name + " at the end (median)", format_number(q.median.back()));
    if (rc.curves.size() > 1) {
      numbers.emplace_back(number_name + " at the end (IQR)",
                           format_number(q.q1.back()) + " … " + format_number(q.q3.back()));
    }
  }
}

}  // namespace

std::vector<std::string> joint_names(const RunData& run) {
  std::vector<std::string> names;
  if (run.result) {
    for (const auto& j : run.result->joints) names.push_back(j.name);
  }
  if (names.empty() && run.rollout) names = series::names_between(*run.rollout, "q_");
  return names;
}

std::vector<std::string> frame_names(const RunData& run) {
  if (!run.rollout) return {};
  return series::names_between(*run.rollout, "pos_", "_x");
}

int best_repetition(const RunData& run) {
  if (!run.result || run.result->repetitions.empty()) return 0;
  const auto& reps = run.result->repetitions;
  const bool any_feasible = std::any_of(reps.begin(), reps.end(), [](const Repetition& r) { return r.violations == 0; });
  const Repetition* best = nullptr;
  for (const auto& r : reps) {
    if (any_feasible && r.violations != 0) continue;
    if (!std::isfinite(r.best_fitness)) continue;
    if (best == nullptr || r.best_fitness > best->best_fitness) best = &r;
  }
  return best ? best->rep : reps.front().rep;
}

void fitness(Axes& ax, const RunData& run, Numbers& numbers) {
  ax.title("Best feasible fitness (maximized)").xlabel("evaluations (rollouts)").ylabel("fitness φ");
  const CsvTable* log = log_or_message(ax, run);
  if (!log) return;
  for (const char* c : {"evaluations", "best_feasible_fitness"}) {
    if (!log->has(c)) {
      ax.message(log->source() + ": no column '" + c + "'");
      return;
    }
  }
  RepCurves rc = curves_over_evaluations(*log, "best_feasible_fitness");
  const bool none_feasible = std::all_of(rc.curves.begin(), rc.curves.end(), [](const std::vector<double>& c) {
    return std::none_of(c.begin(), c.end(), [](double v) { return std::isfinite(v); });
  });
  if (none_feasible) {
    ax.message("no feasible point in any repetition: best_feasible_fitness is NaN throughout");
    if (log->has("best_fitness")) {
      RepCurves any = curves_over_evaluations(*log, "best_fitness");
      median_band(ax, any, colors::kVermillion, "best fitness, infeasible", numbers, "best (infeasible) fitness");
    }
    return;
  }
  // A repetition without a feasible point yet is the worst case for a maximized fitness.
  median_band(ax, rc, colors::kBlue, "best feasible fitness", numbers, "best feasible fitness",
              -std::numeric_limits<double>::infinity());
  if (run.result && std::isfinite(run.result->start_fitness)) {
    ax.hline(run.result->start_fitness, {colors::kGrey, 1.5, true, "start point"});
  }
  numbers.emplace_back("repetitions in log.csv", std::to_string(rc.curves.size()));
}

namespace {

// A log.csv column per repetition against evaluations (its median and
// interquartile band over the repetitions), as it is, on a common grid.
void column_band(Axes& ax, const RunData& run, Numbers& numbers, const char* column, Color color, const char* key,
                 const char* what, const char* missing) {
  const CsvTable* log = log_or_message(ax, run);
  if (!log) return;
  for (const char* c : {"evaluations", column}) {
    if (!log->has(c)) {
      ax.message(log->source() + ": no column '" + c + "'" + missing);
      return;
    }
  }
  const auto& evals = log->column("evaluations");
  RepCurves rc;
  rc.reps = series::reps_in(*log);
  const double hi = series::finite_max(evals);
  rc.grid = series::linspace(0.0, std::isfinite(hi) && hi > 0 ? hi : 1.0, 240);
  for (int rep : rc.reps) {
    const auto rows = series::rows_of_rep(*log, rep);
    rc.curves.push_back(series::step_at(series::pick(evals, rows), series::pick(log->column(column), rows), rc.grid));
  }
  ax.include_y(0.0);
  median_band(ax, rc, color, key, numbers, what);
}

}  // namespace

void violation(Axes& ax, const RunData& run, Numbers& numbers) {
  ax.title("Summed constraint violation of each iteration's best candidate")
      .xlabel("evaluations (rollouts)")
      .ylabel("Σ max(0, g) (constraint units)");
  // Per-iteration values, not best-so-far: show them as they are, on the grid.
  column_band(ax, run, numbers, "violation", colors::kVermillion, "violation", "violation of the iteration's best", "");
}

void unsafe(Axes& ax, const RunData& run, Numbers& numbers) {
  ax.title("Cumulative unsafe rollouts (a constraint violated or stopped early)")
      .xlabel("evaluations (rollouts)")
      .ylabel("unsafe rollouts so far");
  column_band(ax, run, numbers, "unsafe_evaluations", colors::kBlue, "unsafe", "cumulative unsafe rollouts",
              " (a run before unsafe counting)");
}

void priorities(Axes& ax, const RunData& run, Numbers& numbers) {
  ax.title("Task priorities α_i(t) of the best solution").xlabel("time t (s)").ylabel("priority α (0 … 1)");
  const auto [t, time] = rollout_with_time(ax, run);
  if (!t) return;
  const auto tasks = series::names_between(*t, "alpha_");
  if (tasks.empty()) return add_no_columns_message(ax, *t, "alpha_<task>");
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const auto& a = t->column("alpha_" + tasks[i]);
    ax.line(*time, a, series_style(i, tasks[i], 2.5));
    double sum = 0;
    int n = 0;
    for (double v : a) {
      if (std::isfinite(v)) {
        sum += v;
        ++n;
      }
    }
    numbers.emplace_back("mean α of " + tasks[i], n ? fixed(sum / n, 3) : "n/a");
  }
  ax.include_y(0.0).include_y(1.0);
}

void torque(Axes& ax, const RunData& run, const std::string& joint, Numbers& numbers) {
  // Seven small panels: no legend boxes, the title names the dashed limit.
  ax.title(joint).xlabel("time t (s)").ylabel("torque u (N·m)").legend(LegendPlace::kNone);
  const auto [t, time] = rollout_with_time(ax, run);
  if (!t) return;
  const std::string col = "u_" + joint;
  if (!t->has(col)) {
    ax.message(t->source() + ": no column '" + col + "'");
    return;
  }
  const auto& u = t->column(col);
  ax.line(*time, u, {colors::kBlue, 2.0, false, "u"});
  const JointInfo* info = joint_info(run, joint);
  const double peak = abs_max(u);
  if (info && info->effort_Nm > 0) {
    ax.title(joint + " (dashed: limit ±" + format_number(info->effort_Nm) + " N·m)");
    ax.hline(info->effort_Nm, {colors::kVermillion, 1.5, true, "±limit " + format_number(info->effort_Nm) + " N·m"});
    ax.hline(-info->effort_Nm, {colors::kVermillion, 1.5, true, {}});
    numbers.emplace_back("peak |u| of " + joint, format_number(peak) + " N·m (" +
                                                     fixed(100.0 * peak / info->effort_Nm, 1) + " % of the limit)");
  } else {
    ax.message("no effort limit for " + joint + " in result.json");
    numbers.emplace_back("peak |u| of " + joint, format_number(peak) + " N·m");
  }
}

void torque_ratio(Axes& ax, const RunData& run, Numbers& numbers) {
  ax.title("Torques relative to their limits").xlabel("time t (s)").ylabel("|u| / effort limit");
  const auto [t, time] = rollout_with_time(ax, run);
  if (!t) return;
  const auto joints = joint_names(run);
  double worst = kNaN;
  std::string worst_joint;
  std::size_t plotted = 0;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const JointInfo* info = joint_info(run, joints[i]);
    if (!info || info->effort_Nm <= 0 || !t->has("u_" + joints[i])) continue;
    std::vector<double> r;
    for (double u : t->column("u_" + joints[i])) r.push_back(std::abs(u) / info->effort_Nm);
    const double peak = series::finite_max(r);
    if (std::isfinite(peak) && !(peak <= worst)) {
      worst = peak;
      worst_joint = joints[i];
    }
    ax.line(*time, r, series_style(i, joints[i], 1.8));
    ++plotted;
  }
  if (plotted == 0) {
    ax.message("no u_<joint> columns with effort limits (result.json model.joints)");
    return;
  }
  ax.hline(1.0, {colors::kVermillion, 1.5, true, "limit"}).include_y(0.0);
  numbers.emplace_back("largest |u| / limit", fixed(worst, 3) + " (" + worst_joint + ")");
}

namespace {

// Positions or velocities of every joint scaled so that the limits are ±1.
void normalized_joints(Axes& ax, const RunData& run, const std::string& prefix, bool positions, Numbers& numbers) {
  const auto [t, time] = rollout_with_time(ax, run);
  if (!t) return;
  const auto joints = joint_names(run);
  double worst = kNaN;
  std::string worst_joint;
  std::vector<std::string> unlimited;
  std::size_t plotted = 0;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string col = prefix + joints[i];
    if (!t->has(col)) continue;
    const JointInfo* info = joint_info(run, joints[i]);
    std::vector<double> n;
    if (positions) {
      if (!info || !std::isfinite(info->lower_rad) || !std::isfinite(info->upper_rad) ||
          !(info->upper_rad > info->lower_rad)) {
        unlimited.push_back(joints[i]);
        continue;
      }
      for (double q : t->column(col)) n.push_back(2.0 * (q - info->lower_rad) / (info->upper_rad - info->lower_rad) - 1.0);
    } else {
      if (!info || !(info->velocity_rad_s > 0)) {
        unlimited.push_back(joints[i]);
        continue;
      }
      for (double qd : t->column(col)) n.push_back(qd / info->velocity_rad_s);
    }
    const double peak = abs_max(n);
    if (std::isfinite(peak) && !(peak <= worst)) {
      worst = peak;
      worst_joint = joints[i];
    }
    ax.line(*time, n, series_style(i, joints[i], 1.8));
    ++plotted;
  }
  if (!unlimited.empty()) {
    std::string list;
    for (const auto& j : unlimited) list += (list.empty() ? "" : ", ") + j;
    ax.message("no " + std::string(positions ? "position" : "velocity") + " limits in result.json for: " + list);
  }
  if (plotted == 0) {
    if (unlimited.empty()) add_no_columns_message(ax, *t, prefix + "<joint>");
    return;
  }
  ax.hline(1.0, {colors::kVermillion, 1.5, true, "limits"}).hline(-1.0, {colors::kVermillion, 1.5, true, {}});
  numbers.emplace_back(std::string("largest |") + (positions ? "q" : "q̇") + "| relative to its limit",
                       fixed(worst, 3) + " (" + worst_joint + ")");
}

}  // namespace

void positions(Axes& ax, const RunData& run, Numbers& numbers) {
  ax.title("Joint positions, normalized: ±1 = lower / upper limit").xlabel("time t (s)").ylabel("2(q − q_min)/(q_max − q_min) − 1");
  normalized_joints(ax, run, "q_", true, numbers);
}

void velocities(Axes& ax, const RunData& run, Numbers& numbers) {
  ax.title("Joint velocities, normalized: ±1 = velocity limit").xlabel("time t (s)").ylabel("q̇ / q̇_max");
  normalized_joints(ax, run, "qd_", false, numbers);
}

void task_errors(Axes& ax, const RunData& run, Numbers& numbers) {
  ax.title("Task errors").xlabel("time t (s)").ylabel("error norm ‖e‖ (m or rad)");
  const auto [t, time] = rollout_with_time(ax, run);
  if (!t) return;
  const auto tasks = series::names_between(*t, "err_");
  if (tasks.empty()) return add_no_columns_message(ax, *t, "err_<task>");
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const auto& e = t->column("err_" + tasks[i]);
    ax.line(*time, e, series_style(i, tasks[i]));
    double last = kNaN;
    for (double v : e) {
      if (std::isfinite(v)) last = v;
    }
    numbers.emplace_back("final error of " + tasks[i], format_number(last));
  }
  ax.include_y(0.0);
}

void distances(Axes& ax, const RunData& run, Numbers& numbers) {
  ax.title("Check point to obstacle distances").xlabel("time t (s)").ylabel("distance (m)");
  const auto [t, time] = rollout_with_time(ax, run);
  if (!t) return;
  const auto pairs = series::names_between(*t, "dist_");
  if (pairs.empty()) return add_no_columns_message(ax, *t, "dist_<checkpoint>__<obstacle>");
  double closest = kNaN, closest_t = kNaN;
  std::string closest_pair;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const auto& d = t->column("dist_" + pairs[i]);
    std::string label = pairs[i];
    if (const auto sep = label.find("__"); sep != std::string::npos) label.replace(sep, 2, " ↔ ");
    ax.line(*time, d, series_style(i, label));
    for (std::size_t k = 0; k < d.size(); ++k) {
      if (std::isfinite(d[k]) && !(d[k] >= closest)) {
        closest = d[k];
        closest_t = (*time)[k];
        closest_pair = label;
      }
    }
  }
  if (run.result && run.result->clearance_m > 0) {
    ax.hline(run.result->clearance_m, {colors::kVermillion, 1.8, true, "clearance " + format_number(run.result->clearance_m) + " m"});
    numbers.emplace_back("clearance", format_number(run.result->clearance_m) + " m");
  } else {
    ax.message(run.result ? "result.json: no clearance_m in model" : "result.json unavailable: clearance unknown");
  }
  if (std::isfinite(closest)) {
    ax.markers({closest_t}, {closest}, {colors::kBlack, Marker::kDiamond, 10.0, false, "closest approach"});
    numbers.emplace_back("closest approach", format_number(closest) + " m (" + closest_pair + ", t = " +
                                                 format_number(closest_t) + " s)");
  }
  ax.include_y(0.0);
}

namespace {

// Outline of an obstacle projected on the view plane (convex, counter-clockwise).
std::vector<Eigen::Vector2d> obstacle_outline(const ObstacleInfo& o, const View& view) {
  std::vector<Eigen::Vector2d> pts;
  if (o.type == "sphere") {
    const Eigen::Vector2d c = view.project(o.center_m);
    for (int k = 0; k < 64; ++k) {
      const double a = 2 * std::numbers::pi * k / 64;
      pts.emplace_back(c + o.radius_m * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
    return pts;
  }
  std::vector<Eigen::Vector2d> corners;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d local((i & 1 ? 1 : -1) * o.half_extents_m.x(), (i & 2 ? 1 : -1) * o.half_extents_m.y(),
                                (i & 4 ? 1 : -1) * o.half_extents_m.z());
    corners.push_back(view.project(o.center_m + o.rotation * local));
  }
  return engine::planar_convex_hull(corners);
}

}  // namespace

void paths(Axes& ax, const RunData& run, const View& view, const std::string& view_name, Numbers& numbers) {
  const bool top = view_name == "top";
  ax.title(top ? "Top view (x–y)" : "Side view (x–z)").xlabel("x (m)").ylabel(top ? "y (m)" : "z (m)").equal_aspect();
  if (run.result) {
    for (std::size_t i = 0; i < run.result->obstacles.size(); ++i) {
      const auto& o = run.result->obstacles[i];
      const auto outline = obstacle_outline(o, view);
      std::vector<double> xs, ys;
      for (const auto& p : outline) {
        xs.push_back(p.x());
        ys.push_back(p.y());
      }
      ax.polygon(xs, ys, colors::kLightGrey, colors::kGrey, 1.0, i == 0 ? "obstacle" : "");
      // Name just above the outline's top-left corner: the centre is where
      // targets and paths tend to be.
      const double top_m = *std::max_element(ys.begin(), ys.end());
      const double left = *std::min_element(xs.begin(), xs.end());
      const double height = top_m - *std::min_element(ys.begin(), ys.end());
      ax.text(left, top_m + std::max(0.04 * height, 0.015), o.name, Color{70, 70, 70});
    }
  } else {
    ax.message(run.result_error.empty() ? "result.json missing: obstacles unknown" : run.result_error);
  }
  if (run.scenario) {
    for (std::size_t i = 0; i < run.scenario->targets.size(); ++i) {
      const Eigen::Vector2d g = view.project(run.scenario->targets[i].position_m);
      ax.markers({g.x()}, {g.y()}, {colors::kBlack, Marker::kStar, 14.0, true, i == 0 ? "target (goal)" : ""});
      ax.text(g.x(), g.y(), "    " + run.scenario->targets[i].task, colors::kBlack);
    }
  }
  const CsvTable* t = rollout_or_message(ax, run);
  if (!t) return;
  const auto frames = frame_names(run);
  if (frames.empty()) return add_no_columns_message(ax, *t, "pos_<frame>_x/_y/_z");
  robust_paths(ax, run, view, top, numbers);  // K > 1 only; under the nominal paths
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const std::string base = "pos_" + frames[i] + "_";
    if (!t->has(base + "y") || !t->has(base + "z")) {
      ax.message(t->source() + ": " + base + "y/z missing");
      continue;
    }
    const auto& x = t->column(base + "x");
    const auto& y = t->column(base + "y");
    const auto& z = t->column(base + "z");
    std::vector<double> u, v;
    double length = 0;
    for (std::size_t k = 0; k < x.size(); ++k) {
      const Eigen::Vector2d p = view.project({x[k], y[k], z[k]});
      u.push_back(p.x());
      v.push_back(p.y());
      if (k > 0 && std::isfinite(x[k] + y[k] + z[k] + x[k - 1] + y[k - 1] + z[k - 1])) {
        length += std::hypot(x[k] - x[k - 1], y[k] - y[k - 1], z[k] - z[k - 1]);
      }
    }
    const Color c = series_color(i);
    ax.line(u, v, {c, i == 0 ? 2.5 : 1.6, series_dashed(i), frames[i]});
    // Start and end of every path; the legend names them once.
    const bool first = i == 0;
    std::size_t s = 0, e = u.size();
    while (s < u.size() && !std::isfinite(u[s] + v[s])) ++s;
    while (e > s && !std::isfinite(u[e - 1] + v[e - 1])) --e;
    if (s < e) {
      ax.markers({u[s]}, {v[s]}, {c, Marker::kCircle, 10.0, true, first ? "start" : ""});
      ax.markers({u[e - 1]}, {v[e - 1]}, {c, Marker::kSquare, 10.0, false, first ? "end" : ""});
    }
    if (top) numbers.emplace_back("path length of " + frames[i], format_number(length) + " m");
  }
}

}  // namespace safeprio::reports::panels
