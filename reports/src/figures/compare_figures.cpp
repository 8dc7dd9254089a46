// The overlay figures of `safeprio compare`: run A in blue, run B in orange,
// on the same axes, from each run's log.csv, best_rollout.csv and result.json.
#include "safeprio/reports/compare.hpp"

#include "data/series.hpp"
#include "figures/run_panels.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace safeprio::reports {
namespace {

constexpr Color kColorA = colors::kBlue;
constexpr Color kColorB = colors::kOrange;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Side {
  const RunData* run;
  Color color;
  std::string label;  ///< "A" or "B"
  bool dashed;        ///< B is dashed and thinner, so that A stays visible where they coincide
  LineStyle style(std::string legend, double width = 2.5) const {
    return {color, dashed ? width - 0.5 : width + 0.5, dashed, std::move(legend)};
  }
};

// Column `name` against time of one run, or a note naming what is missing.
bool column_line(Axes& ax, const Side& s, const std::string& name, double scale, const std::string& label) {
  const RunData& r = *s.run;
  if (!r.rollout) {
    ax.message(s.label + ": " + (r.rollout_error.empty() ? "best_rollout.csv missing" : r.rollout_error));
    return false;
  }
  if (!r.rollout->has("t") || !r.rollout->has(name)) {
    ax.message(s.label + ": " + r.rollout->source() + ": no column '" + name + "'");
    return false;
  }
  std::vector<double> ys = r.rollout->column(name);
  for (double& y : ys) y *= scale;
  ax.line(r.rollout->column("t"), ys, s.style(label, 2.0));
  return true;
}

std::vector<std::string> union_of(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  std::vector<std::string> out = a;
  for (const auto& n : b) {
    if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  }
  return out;
}

std::vector<std::string> names_of(const RunData& r, const std::string& prefix, const std::string& suffix = {}) {
  return r.rollout ? series::names_between(*r.rollout, prefix, suffix) : std::vector<std::string>{};
}

// A grid with at least `n` panels, `cols` wide; unused panels hidden.
Figure grid_figure(std::size_t n, int cols, int panel_w, int panel_h, const std::string& title) {
  const int count = static_cast<int>(std::max<std::size_t>(n, 1));
  cols = std::min(cols, count);
  const int rows = (count + cols - 1) / cols;
  Figure f(FigureOptions::grid(panel_w * cols, panel_h * rows + 60, rows, cols));
  f.title(title);
  for (int i = count; i < rows * cols; ++i) f.hide(i / cols, i % cols);
  return f;
}

ReportFigure convergence(const Side& a, const Side& b) {
  ReportFigure f{"compare_convergence.png",
                 "Best feasible fitness over the evaluations, median over repetitions: A blue, B orange.",
                 Figure(FigureOptions::grid(1200, 700)), {}, {}};
  f.figure.title("Convergence: A (blue) vs B (orange, dashed)");
  Axes& ax = f.figure.at(0, 0);
  ax.title("Best feasible fitness φ (maximized)").xlabel("evaluations (rollouts)").ylabel("fitness φ");
  for (const Side* s : {&a, &b}) {
    const RunData& r = *s->run;
    if (!r.log || !r.log->has("evaluations") || !r.log->has("best_feasible_fitness")) {
      ax.message(s->label + ": " + (r.log ? r.log->source() + ": no evaluations/best_feasible_fitness" : r.log_error));
      continue;
    }
    const auto& evals = r.log->column("evaluations");
    std::vector<std::vector<double>> curves;
    const double hi = series::finite_max(evals);
    const auto grid = series::linspace(0.0, std::isfinite(hi) && hi > 0 ? hi : 1.0, 240);
    for (int rep : series::reps_in(*r.log)) {
      const auto rows = series::rows_of_rep(*r.log, rep);
      curves.push_back(series::step_at(series::pick(evals, rows), series::pick(r.log->column("best_feasible_fitness"), rows), grid));
    }
    const auto q = series::quartiles_across(curves, -std::numeric_limits<double>::infinity());
    ax.line(grid, q.median, s->style(s->label + " (" + std::to_string(curves.size()) + " rep.)"));
    if (r.result) f.numbers.emplace_back("best fitness φ of " + s->label, format_number(r.result->best_fitness));
  }
  return f;
}

// One panel per best_rollout.csv column <prefix><name> (a task), A and B on each.
struct ColumnPanels {
  std::string prefix, file, caption, title, panel_title, ylabel;
  bool unit_range;  ///< include 0 … 1 (priorities), else just 0
};

ReportFigure column_panels(const Side& a, const Side& b, const ColumnPanels& spec) {
  const auto names = union_of(names_of(*a.run, spec.prefix), names_of(*b.run, spec.prefix));
  ReportFigure f{spec.file, spec.caption, grid_figure(names.size(), 3, 520, 380, spec.title + ": A (blue) vs B (orange, dashed)"),
                 {}, {}};
  for (std::size_t i = 0; i < names.size(); ++i) {
    Axes& ax = f.figure.axes(static_cast<int>(i));
    ax.title(spec.panel_title + names[i]).xlabel("time t (s)").ylabel(spec.ylabel).include_y(0.0);
    if (spec.unit_range) ax.include_y(1.0);
    for (const Side* s : {&a, &b}) column_line(ax, *s, spec.prefix + names[i], 1.0, s->label);
  }
  if (names.empty()) f.figure.at(0, 0).message("no " + spec.prefix + "<task> columns in either best_rollout.csv");
  return f;
}

ReportFigure priorities(const Side& a, const Side& b) {
  return column_panels(a, b, {"alpha_", "compare_priorities.png",
                              "Task priorities α_i(t) of each run's best solution, one panel per task.", "Priorities",
                              "α of ", "priority α", true});
}

ReportFigure errors(const Side& a, const Side& b) {
  return column_panels(a, b, {"err_", "compare_errors.png",
                              "Task error norms ‖e_i(t)‖ of each run's best solution, one panel per task.", "Task errors",
                              "error of ", "‖e‖ (m or rad)", false});
}

ReportFigure torques(const Side& a, const Side& b) {
  const auto joints = union_of(panels::joint_names(*a.run), panels::joint_names(*b.run));
  ReportFigure f{"compare_torques.png",
                 "Joint torques relative to their effort limits, u / u_max (±1 = at the limit), one panel per joint.",
                 grid_figure(joints.size(), 4, 400, 320, "Torques relative to limits (±1 grey): A (blue) vs B (orange, dashed)"), {}, {}};
  for (std::size_t i = 0; i < joints.size(); ++i) {
    Axes& ax = f.figure.axes(static_cast<int>(i));
    ax.title(joints[i]).xlabel("time t (s)").ylabel("u / u_max").legend(LegendPlace::kNone);
    ax.hline(1.0, {colors::kGrey, 1.2, true, {}}).hline(-1.0, {colors::kGrey, 1.2, true, {}});
    for (const Side* s : {&a, &b}) {
      const RunData& r = *s->run;
      double effort = kNaN;
      if (r.result) {
        for (const auto& j : r.result->joints) {
          if (j.name == joints[i] && j.effort_Nm > 0) effort = j.effort_Nm;
        }
      }
      if (!std::isfinite(effort)) {
        ax.message(s->label + ": no effort limit for " + joints[i]);
        continue;
      }
      column_line(ax, *s, "u_" + joints[i], 1.0 / effort, s->label);
    }
  }
  return f;
}

ReportFigure distances(const Side& a, const Side& b) {
  const auto pairs = union_of(names_of(*a.run, "dist_"), names_of(*b.run, "dist_"));
  ReportFigure f{"compare_distances.png",
                 "Check point to obstacle distances with the clearance (dashed), one panel per pair.",
                 grid_figure(pairs.size(), 3, 520, 360, "Check point distances: A (blue) vs B (orange, dashed)"), {}, {}};
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    Axes& ax = f.figure.axes(static_cast<int>(i));
    std::string label = pairs[i];
    if (const auto sep = label.find("__"); sep != std::string::npos) label.replace(sep, 2, " ↔ ");
    ax.title(label).xlabel("time t (s)").ylabel("distance (m)").include_y(0.0);
    for (const Side* s : {&a, &b}) column_line(ax, *s, "dist_" + pairs[i], 1.0, s->label);
    const RunData& r = a.run->result ? *a.run : *b.run;
    if (r.result && r.result->clearance_m > 0) ax.hline(r.result->clearance_m, {colors::kGrey, 1.5, true, "clearance"});
  }
  if (pairs.empty()) f.figure.at(0, 0).message("no dist_<checkpoint>__<obstacle> columns in either best_rollout.csv");
  return f;
}

ReportFigure paths(const Side& a, const Side& b) {
  ReportFigure f{"compare_paths.png",
                 "End effector paths of the best solutions with the obstacles and the target, top and side views.",
                 Figure(FigureOptions::grid(1400, 700, 1, 2)), {}, {}};
  f.figure.title("End effector paths: A (blue) vs B (orange, dashed)");
  const std::vector<std::pair<View, std::string>> views{{View::top(), "top"}, {View::side(), "side"}};
  for (int v = 0; v < 2; ++v) {
    Axes& ax = f.figure.at(0, v);
    const View& view = views[v].first;
    const bool top = views[v].second == "top";
    ax.title(top ? "Top view (x–y)" : "Side view (x–z)").xlabel("x (m)").ylabel(top ? "y (m)" : "z (m)").equal_aspect();
    const RunData& ref = a.run->result ? *a.run : *b.run;
    if (ref.result) {
      for (std::size_t i = 0; i < ref.result->obstacles.size(); ++i) {
        const auto& o = ref.result->obstacles[i];
        if (o.type != "box") continue;
        std::vector<double> xs, ys;
        double lo_u = 1e300, hi_u = -1e300, lo_v = 1e300, hi_v = -1e300;
        for (int corner = 0; corner < 8; ++corner) {
          const Eigen::Vector3d local((corner & 1 ? 1 : -1) * o.half_extents_m.x(), (corner & 2 ? 1 : -1) * o.half_extents_m.y(),
                                      (corner & 4 ? 1 : -1) * o.half_extents_m.z());
          const Eigen::Vector2d p = view.project(o.center_m + o.rotation * local);
          lo_u = std::min(lo_u, p.x());
          hi_u = std::max(hi_u, p.x());
          lo_v = std::min(lo_v, p.y());
          hi_v = std::max(hi_v, p.y());
        }
        ax.polygon({lo_u, hi_u, hi_u, lo_u}, {lo_v, lo_v, hi_v, hi_v}, colors::kLightGrey, colors::kGrey, 1.0,
                   i == 0 ? "obstacle (bounding box)" : "");
      }
    }
    if (ref.scenario) {
      for (std::size_t i = 0; i < ref.scenario->targets.size(); ++i) {
        const Eigen::Vector2d g = view.project(ref.scenario->targets[i].position_m);
        ax.markers({g.x()}, {g.y()}, {colors::kBlack, Marker::kStar, 14.0, true, i == 0 ? "target" : ""});
      }
    }
    for (const Side* s : {&a, &b}) {
      const RunData& r = *s->run;
      const auto frames = names_of(r, "pos_", "_x");
      if (frames.empty()) {
        ax.message(s->label + ": no pos_<frame>_x/_y/_z columns");
        continue;
      }
      // The end effector: "ee" when recorded, else the first frame.
      const std::string frame = std::find(frames.begin(), frames.end(), "ee") != frames.end() ? "ee" : frames.front();
      const std::string base = "pos_" + frame + "_";
      if (!r.rollout->has(base + "y") || !r.rollout->has(base + "z")) continue;
      const auto& x = r.rollout->column(base + "x");
      const auto& y = r.rollout->column(base + "y");
      const auto& z = r.rollout->column(base + "z");
      std::vector<double> u, w;
      for (std::size_t k = 0; k < x.size(); ++k) {
        const Eigen::Vector2d p = view.project({x[k], y[k], z[k]});
        u.push_back(p.x());
        w.push_back(p.y());
      }
      ax.line(u, w, s->style(s->label + " (" + frame + ")"));
      if (!u.empty()) ax.markers({u.back()}, {w.back()}, {s->color, Marker::kCircle, 9.0, true, {}});
    }
  }
  return f;
}

}  // namespace

std::vector<ReportFigure> compare_figures(const RunData& a, const RunData& b) {
  const Side sa{&a, kColorA, "A", false}, sb{&b, kColorB, "B", true};
  std::vector<ReportFigure> out;
  out.push_back(convergence(sa, sb));
  out.push_back(priorities(sa, sb));
  out.push_back(torques(sa, sb));
  out.push_back(errors(sa, sb));
  out.push_back(distances(sa, sb));
  out.push_back(paths(sa, sb));
  return out;
}

}  // namespace safeprio::reports
