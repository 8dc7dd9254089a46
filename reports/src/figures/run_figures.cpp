// The nine figures of one optimization run (plus balance.png for a floating base and robustness.png for K > 1)
// (docs/FORMATS.md, report files), built from panels.
#include "figures/run_panels.hpp"
#include "data/series.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace safeprio::reports {
namespace {

using panels::Numbers;

std::string run_title(const RunData& run, const std::string& what) {
  if (!run.result) return what + " — " + run.dir.filename().string();
  return what + " — " + run.result->scenario + ", " + run.result->algo + ", seed " + std::to_string(run.result->seed);
}


void note_inputs(ReportFigure& f, const RunData& run, bool result, bool log, bool rollout) {
  if (result && !run.result) f.problems.push_back(run.result_error);
  if (log && !run.log) f.problems.push_back(run.log_error);
  if (rollout && !run.rollout) f.problems.push_back(run.rollout_error);
}

ReportFigure convergence(const RunData& run) {
  ReportFigure f{"convergence.png",
                 "Best feasible fitness, summed constraint violation and cumulative unsafe rollouts against "
                 "evaluations (median and interquartile band over repetitions; paper Fig. 8B, plus the unsafe "
                 "count of docs/SAFE_LEARNING.md).",
                 Figure(FigureOptions::grid(1200, 1300, 3, 1)), {}, {}};
  f.figure.title(run_title(run, "Convergence"));
  panels::fitness(f.figure.at(0, 0), run, f.numbers);
  panels::violation(f.figure.at(1, 0), run, f.numbers);
  panels::unsafe(f.figure.at(2, 0), run, f.numbers);
  note_inputs(f, run, false, true, false);
  return f;
}

ReportFigure priorities(const RunData& run) {
  ReportFigure f{"priorities.png", "Task priorities α_i(t) of the best solution (paper Fig. 8C).",
                 Figure(FigureOptions::grid(1200, 650, 1, 1)), {}, {}};
  f.figure.title(run_title(run, "Task priorities"));
  panels::priorities(f.figure.at(0, 0), run, f.numbers);
  note_inputs(f, run, false, false, true);
  return f;
}

ReportFigure torques(const RunData& run) {
  const auto joints = panels::joint_names(run);
  const int n = std::max<int>(1, static_cast<int>(joints.size()));
  const int cols = n == 1 ? 1 : 2;
  const int rows = (n + cols - 1) / cols;
  ReportFigure f{"torques.png", "Joint torques of the best solution with their ±effort limits (paper Fig. 8D).",
                 Figure(FigureOptions::grid(1300, 90 + 270 * rows, rows, cols)), {}, {}};
  f.figure.title(run_title(run, "Joint torques"));
  if (joints.empty()) {
    f.figure.at(0, 0).title("Joint torques").xlabel("time t (s)").ylabel("torque u (N·m)");
    f.figure.at(0, 0).message("no joints known: result.json has no model.joints and best_rollout.csv no q_<joint> columns" +
                              std::string(run.rollout ? "" : " (" + run.rollout_error + ")"));
  }
  for (int i = 0; i < static_cast<int>(joints.size()); ++i) {
    panels::torque(f.figure.axes(i), run, joints[static_cast<std::size_t>(i)], f.numbers);
  }
  for (int i = static_cast<int>(joints.size()); i < rows * cols; ++i) {
    if (i > 0) f.figure.hide(i / cols, i % cols);
  }
  note_inputs(f, run, true, false, true);
  return f;
}

ReportFigure joints(const RunData& run) {
  ReportFigure f{"joints.png", "Joint positions and velocities normalized to their limits (±1 = at the limit).",
                 Figure(FigureOptions::grid(1200, 900, 2, 1)), {}, {}};
  f.figure.title(run_title(run, "Joint positions and velocities"));
  panels::positions(f.figure.at(0, 0), run, f.numbers);
  panels::velocities(f.figure.at(1, 0), run, f.numbers);
  note_inputs(f, run, true, false, true);
  return f;
}

ReportFigure errors_distances(const RunData& run) {
  ReportFigure f{"errors_distances.png",
                 "Task errors over time, and check point to obstacle distances with the clearance line.",
                 Figure(FigureOptions::grid(1200, 900, 2, 1)), {}, {}};
  f.figure.title(run_title(run, "Task errors and obstacle distances"));
  panels::task_errors(f.figure.at(0, 0), run, f.numbers);
  panels::distances(f.figure.at(1, 0), run, f.numbers);
  note_inputs(f, run, true, false, true);
  return f;
}

ReportFigure paths(const RunData& run) {
  const std::string robust =
      robust_figures_apply(run)
          ? " Thin light lines in the end effector's colour: its paths of the best's perturbed training rollouts "
            "(robust_rollouts.csv; the obstacles drawn are the nominal ones)."
          : "";
  ReportFigure f{"paths.png", "End effector and check point paths with the obstacles, top and side views." + robust,
                 Figure(FigureOptions::grid(1400, 700, 1, 2)), {}, {}};
  f.figure.title(run_title(run, "Paths"));
  panels::paths(f.figure.at(0, 0), run, View::top(), "top", f.numbers);
  panels::paths(f.figure.at(0, 1), run, View::side(), "side", f.numbers);
  note_inputs(f, run, true, false, true);
  return f;
}

// --- CMA-ES internals (pycma's 2×2 layout) -----------------------------------

ReportFigure cmaes(const RunData& run) {
  ReportFigure f{"cmaes.png",
                 "CMA-ES internals of the best repetition: fitness, step size σ and axis ratio, distribution mean and "
                 "per-coordinate standard deviations against iterations (pycma's layout).",
                 Figure(FigureOptions::grid(1400, 1000, 2, 2)), {}, {}};
  const int rep = panels::best_repetition(run);
  f.figure.title(run_title(run, "CMA-ES internals, repetition " + std::to_string(rep)));
  Axes& fit = f.figure.at(0, 0);
  Axes& sig = f.figure.at(0, 1);
  Axes& mean = f.figure.at(1, 0);
  Axes& std_ax = f.figure.at(1, 1);
  fit.title("Fitness").xlabel("iteration").ylabel("fitness φ");
  sig.title("Step size σ and axis ratio").xlabel("iteration").ylabel("σ, axis ratio (log)").yscale(Scale::kLog);
  mean.title("Mean of the search distribution").xlabel("iteration").ylabel("parameter value");
  std_ax.title("Standard deviations σ·√C_ii").xlabel("iteration").ylabel("standard deviation (log)").yscale(Scale::kLog);
  if (!run.log) {
    for (Axes* a : {&fit, &sig, &mean, &std_ax}) a->message(run.log_error);
    f.problems.push_back(run.log_error);
    return f;
  }
  const CsvTable& log = *run.log;
  const auto rows = series::rows_of_rep(log, rep);
  if (rows.empty()) {
    for (Axes* a : {&fit, &sig, &mean, &std_ax}) a->message(log.source() + ": no rows of repetition " + std::to_string(rep));
    return f;
  }
  std::vector<double> it = log.has("iteration") ? series::pick(log.column("iteration"), rows) : series::linspace(0, rows.size() - 1.0, rows.size());
  for (const auto& [col, label, color] : {std::tuple{"fitness", "iteration's best candidate", colors::kSkyBlue},
                                          std::tuple{"best_fitness", "best so far (dashed)", colors::kBlue},
                                          std::tuple{"best_feasible_fitness", "best feasible so far", colors::kBluishGreen}}) {
    // Dashed "best so far" stays visible where the feasible curve lies on it.
    const bool dashed = std::string(col) == "best_fitness";
    if (log.has(col)) fit.line(it, series::pick(log.column(col), rows), {color, dashed ? 3.0 : 2.0, dashed, label});
  }
  if (!fit.has_data()) fit.message(log.source() + ": no fitness columns");
  const std::string algo = run.result ? run.result->algo : std::string("this algorithm");
  bool any_sigma = false;
  for (const auto& [col, label, color] : {std::tuple{"sigma", "σ", colors::kBluishGreen},
                                          std::tuple{"axis_ratio", "axis ratio", colors::kVermillion}}) {
    if (!log.has(col)) continue;
    const auto v = series::pick(log.column(col), rows);
    if (std::any_of(v.begin(), v.end(), [](double x) { return std::isfinite(x) && x > 0; })) {
      sig.line(it, v, {color, 2.0, false, label});
      any_sigma = true;
      double last = std::numeric_limits<double>::quiet_NaN();
      for (double x : v) {
        if (std::isfinite(x)) last = x;
      }
      f.numbers.emplace_back(std::string("final ") + label, format_number(last));
    }
  }
  if (!any_sigma) sig.message("no σ / axis ratio in log.csv (" + algo + " keeps no CMA-ES state)");
  const auto means = series::names_between(log, "mean_");
  const auto stds = series::names_between(log, "std_");
  for (std::size_t i = 0; i < means.size(); ++i) {
    mean.line(it, series::pick(log.column("mean_" + means[i]), rows), {series_color(i), 1.8, series_dashed(i), "x" + means[i]});
  }
  for (std::size_t i = 0; i < stds.size(); ++i) {
    std_ax.line(it, series::pick(log.column("std_" + stds[i]), rows), {series_color(i), 1.8, series_dashed(i), "x" + stds[i]});
  }
  if (means.size() > 8) mean.legend(LegendPlace::kNone);
  if (stds.size() > 8) std_ax.legend(LegendPlace::kNone);
  if (!mean.has_data()) mean.message("no mean_<i> columns in log.csv (" + algo + ")");
  if (!std_ax.has_data()) std_ax.message("no std_<i> columns in log.csv (" + algo + ")");
  f.numbers.emplace_back("iterations of repetition " + std::to_string(rep), std::to_string(rows.size()));
  return f;
}

// --- summary ---------------------------------------------------------------------

ReportFigure summary(const RunData& run) {
  ReportFigure f{"summary.png", "One-page summary: the key panels with the run's identity and results.",
                 Figure(FigureOptions::grid(1800, 1100, 2, 3)), {}, {}};
  f.figure.title(run_title(run, "Summary"));
  std::vector<std::string> lines;
  if (run.result) {
    const auto& r = *run.result;
    lines = {r.scenario,
             "algorithm: " + r.algo,
             "seed: " + std::to_string(r.seed),
             "best fitness φ: " + format_number(r.best_fitness),
             "start fitness φ: " + format_number(r.start_fitness),
             "violated constraints: " + std::to_string(r.violations) +
                 (r.constraints.empty() ? "" : " of " + std::to_string(r.constraints.size())),
             "evaluations: " + std::to_string(r.evaluations),
             "repetitions: " + std::to_string(r.repetitions.size()),
             "wall time: " + format_number(r.wall_s) + " s"};
    if (run.audit) {
      lines.push_back(run.audit->touches ? "UNSAFE GEOMETRY: a link touches an obstacle" : "geometry clear (audit.json)");
      lines.push_back(run.audit->summary);
    } else {
      lines.push_back("whole geometry: not audited");
    }
    if (!r.version.empty()) lines.push_back("safeprio " + r.version);
    f.numbers.emplace_back("best fitness", format_number(r.best_fitness));
    f.numbers.emplace_back("violations", std::to_string(r.violations));
  } else {
    lines = {run.dir.filename().string(), "result.json unavailable:", run.result_error};
  }
  f.figure.at(0, 0).text_panel(lines);
  Numbers ignored;  // the individual figures quote these numbers
  panels::fitness(f.figure.at(0, 1), run, ignored);
  panels::priorities(f.figure.at(0, 2), run, ignored);
  panels::distances(f.figure.at(1, 0), run, ignored);
  panels::torque_ratio(f.figure.at(1, 1), run, f.numbers);
  panels::paths(f.figure.at(1, 2), run, View::top(), "top", ignored);
  note_inputs(f, run, true, true, true);
  return f;
}

}  // namespace

ReportFigure filmstrip_figure(const RunData& run, const RobotGeometry* robot,
                              const std::string& no_robot_reason);  // filmstrip.cpp

std::vector<ReportFigure> run_figures(const RunData& run, const RobotGeometry* robot,
                                      const std::string& no_robot_reason) {
  std::vector<ReportFigure> out;
  out.push_back(convergence(run));
  out.push_back(priorities(run));
  out.push_back(torques(run));
  out.push_back(joints(run));
  out.push_back(errors_distances(run));
  out.push_back(paths(run));
  if (balance_figure_applies(run)) out.push_back(balance_figure(run, run.scenario ? run.scenario->balance : std::nullopt));
  if (robust_figures_apply(run)) out.push_back(robustness_figure(run));
  out.push_back(filmstrip_figure(run, robot, no_robot_reason));
  out.push_back(cmaes(run));
  out.push_back(summary(run));
  return out;
}

}  // namespace safeprio::reports
