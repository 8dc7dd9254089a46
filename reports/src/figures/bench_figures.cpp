// Benchmark figures: the paper's Fig. 7 box plots of m1–m4 per algorithm for
// each problem, and the convergence of f − f* from the runs' traces.
#include "safeprio/reports/report.hpp"

#include "data/series.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>

namespace safeprio::reports {
namespace {

struct MetricSpec {
  const char* name;
  const char* title;
  const char* ylabel;
  double BenchRun::*member;
};

constexpr MetricSpec kMetrics[] = {
    {"m1", "m1: distance of the best found to the optimum", "‖x_best − x*‖ (parameter units)", &BenchRun::m1},
    {"m2", "m2: summed violation of the best found", "Σ max(0, g_j) (constraint units)", &BenchRun::m2},
    {"m3", "m3: settling step", "evaluations until within ±2.5 % of final", &BenchRun::m3},
    {"m4", "m4: best objective value (minimized)", "f(x_best) (objective units)", &BenchRun::m4},
};

std::vector<const BenchRun*> runs_of(const BenchData& b, const std::string& problem, const std::string& algo) {
  std::vector<const BenchRun*> out;
  for (const auto& r : b.runs) {
    if (r.problem == problem && r.algo == algo) out.push_back(&r);
  }
  return out;
}

bool wants_log(const std::vector<std::vector<double>>& groups) {
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (const auto& g : groups) {
    for (double v : g) {
      if (!std::isfinite(v)) continue;
      if (v <= 0) return false;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  return std::isfinite(lo) && hi / lo > 100.0;
}

std::string median_text(std::vector<double> v) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  std::sort(v.begin(), v.end());
  return format_number(quantile_sorted(v, 0.5));
}

std::string precise(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

ReportFigure metrics_figure(const BenchData& b, const std::string& problem) {
  // A robot benchmark has no optimum: m2, m3, m4 only (paper Fig. 7 bottom row).
  const bool robot = b.kind == "robot";
  const FigureOptions o = robot ? FigureOptions::grid(1800, 600, 1, 3) : FigureOptions::grid(1400, 1000, 2, 2);
  ReportFigure f{"bench_" + problem + "_metrics.png",
                 "Problem " + problem + ": m1–m4 per algorithm over the repetitions (boxes: quartiles and median; "
                 "whiskers: 1.5 IQR; circles: outliers; paper Fig. 7). A run counts as feasible when m2 ≤ τ, "
                 "the feasibility tolerance of the benchmark (dashed line in the m2 panel), and as a success when "
                 "it is feasible and f − f* ≤ the success tolerance·max(1, |f*|).",
                 Figure(o), {}, {}};
  if (robot)
    f.caption = "Scenario " + problem + ": m2, m3, m4 per algorithm over the repetitions, every run from the "
                "scenario's feasible start (boxes: quartiles and median; whiskers: 1.5 IQR; circles: outliers; paper "
                "Fig. 7 bottom row). m2 > 0: the returned best violates a constraint in a full rollout; m4 = −φ.";
  f.figure.title("Benchmark " + problem + " — metrics over repetitions");
  double f_star = std::numeric_limits<double>::quiet_NaN();
  for (int m = robot ? 1 : 0; m < 4; ++m) {
    const MetricSpec& spec = kMetrics[m];
    std::vector<std::vector<double>> groups;
    std::vector<std::string> names;
    for (const auto& algo : b.algos) {
      const auto runs = runs_of(b, problem, algo);
      if (runs.empty()) continue;
      std::vector<double> v;
      for (const BenchRun* r : runs) {
        v.push_back(r->*spec.member);
        if (std::isfinite(r->f_star)) f_star = r->f_star;
      }
      f.numbers.emplace_back(std::string(spec.name) + " median, " + algo, median_text(v));
      groups.push_back(std::move(v));
      names.push_back(algo);
    }
    Axes& ax = f.figure.axes(robot ? m - 1 : m);
    ax.title(spec.title).ylabel(robot && m == 3 ? "f(x_best) = −φ (fitness, negated)" : spec.ylabel).xlabel("algorithm");
    if (wants_log(groups)) ax.yscale(Scale::kLog);
    ax.boxplot(groups, names);
    if (m == 1 && std::isfinite(b.feasibility_tolerance) && b.feasibility_tolerance > 0 && ax.has_data())
      ax.hline(b.feasibility_tolerance, {colors::kVermillion, 1.5, true, "τ = " + precise(b.feasibility_tolerance)});
    if (m == 3 && std::isfinite(f_star)) ax.hline(f_star, {colors::kVermillion, 1.5, true, "f* = " + precise(f_star)});
    if (!ax.has_data()) ax.message(std::string("no finite ") + spec.name + " values in results.json for " + problem);
  }
  f.numbers.emplace_back("feasibility tolerance τ (m2 ≤ τ)", std::isfinite(b.feasibility_tolerance)
                                                                 ? precise(b.feasibility_tolerance)
                                                                 : std::string("not stated in results.json"));
  for (const auto& algo : b.algos) {
    const auto runs = runs_of(b, problem, algo);
    if (runs.empty()) continue;
    const auto ok = std::count_if(runs.begin(), runs.end(), [](const BenchRun* r) { return r->success; });
    f.numbers.emplace_back("success rate, " + algo,
                           std::to_string(ok) + "/" + std::to_string(runs.size()));
  }
  return f;
}

/// One curve per repetition of `algo` that has a trace: value(row, run) at
/// each grid point where the trace row is feasible by the benchmark's rule
/// (summed violation ≤ tau), +∞ before (no feasible point known yet).
template <class Value>
std::vector<std::vector<double>> feasible_curves(const std::vector<const BenchRun*>& runs,
                                                 const std::vector<double>& grid, double tau, Value value) {
  std::vector<std::vector<double>> curves;
  for (const BenchRun* r : runs) {
    if (r->trace.empty()) continue;
    std::vector<double> xs, ys;
    for (const auto& row : r->trace) {
      xs.push_back(row[0]);
      const bool feasible = std::isfinite(row[1]) && row[2] <= tau;
      ys.push_back(feasible ? value(row, *r) : std::numeric_limits<double>::infinity());
    }
    curves.push_back(series::step_at(xs, ys, grid));
  }
  return curves;
}

/// The feasibility tolerance of a trace row: the benchmark's τ, or g ≤ 0
/// exactly for a results.json that does not state it.
double trace_tolerance(const BenchData& b) {
  return std::isfinite(b.feasibility_tolerance) ? b.feasibility_tolerance : 0.0;
}

/// Without an optimum (robot scenarios): the best feasible f = −φ itself,
/// median and interquartile band per algorithm, linear scale.
ReportFigure robot_convergence(const BenchData& b, const std::string& problem, ReportFigure f, double max_evals) {
  f.caption = "Scenario " + problem + ": best feasible f = −φ (the negated fitness, minimized) against evaluations, "
              "median and interquartile band over repetitions per algorithm. A repetition without a feasible point "
              "yet (a constraint value > 0) counts as +∞, so a median line starts once half of them are feasible.";
  Axes& ax = f.figure.at(0, 0);
  ax.yscale(Scale::kLinear).ylabel("best feasible f = −φ").title("Median and interquartile band over repetitions");
  const auto grid = series::linspace(0.0, max_evals > 0 ? max_evals : 1.0, 240);
  std::size_t i = 0;
  for (const auto& algo : b.algos) {
    const auto runs = runs_of(b, problem, algo);
    if (runs.empty()) continue;
    const auto curves = feasible_curves(runs, grid, trace_tolerance(b),
                                        [](const auto& row, const BenchRun&) { return row[1]; });
    const Color c = series_color(i++);
    if (curves.empty()) continue;
    const auto q = series::quartiles_across(curves, std::numeric_limits<double>::infinity());
    if (curves.size() > 1) ax.band(grid, q.q1, q.q3, c, 0.22);
    ax.line(grid, q.median, {c, 2.5, series_dashed(i - 1), algo + " (" + std::to_string(curves.size()) + " runs)"});
    f.numbers.emplace_back("final median best feasible f, " + algo,
                           std::isinf(q.median.back()) ? "no feasible point in half the runs" : format_number(q.median.back()));
  }
  if (!ax.has_data()) ax.message("no feasible point in any trace of " + problem);
  return f;
}

ReportFigure convergence_figure(const BenchData& b, const std::string& problem) {
  const FigureOptions o = FigureOptions::grid(1200, 750);
  ReportFigure f{"bench_" + problem + "_convergence.png",
                 "Problem " + problem + ": best feasible f − f* against evaluations, median and interquartile band "
                 "over repetitions per algorithm (log scale; values at or below the floor are drawn at the floor; a repetition "
                 "without a feasible point yet (summed violation > τ, the benchmark's feasibility tolerance) counts as +∞, "
                 "so a median line starts once half of them are feasible).",
                 Figure(o), {}, {}};
  f.figure.title("Benchmark " + problem + " — convergence");
  Axes& ax = f.figure.at(0, 0);
  ax.yscale(Scale::kLog).xlabel("evaluations").ylabel("best feasible f − f* (objective units)");
  double floor = std::numeric_limits<double>::quiet_NaN();
  double max_evals = 0;
  for (const auto& r : b.runs) {
    if (r.problem != problem) continue;
    if (std::isfinite(r.f_star)) floor = 1e-12 * std::max(1.0, std::abs(r.f_star));
    for (const auto& row : r.trace) {
      if (std::isfinite(row[0])) max_evals = std::max(max_evals, row[0]);
    }
  }
  if (!std::isfinite(floor) && b.kind == "robot") return robot_convergence(b, problem, std::move(f), max_evals);
  if (!std::isfinite(floor)) {
    ax.message("results.json: no f_star for " + problem + ": f − f* unknown");
    return f;
  }
  ax.title("Median and interquartile band over repetitions")
      .ylabel("best feasible f − f* (floor " + format_number(floor) + ")");
  const auto grid = series::linspace(0.0, max_evals > 0 ? max_evals : 1.0, 240);
  const double tau = trace_tolerance(b);
  std::size_t i = 0;
  for (const auto& algo : b.algos) {
    const auto runs = runs_of(b, problem, algo);
    if (runs.empty()) continue;
    // f_best is the best overall while nothing feasible is known: such rows
    // have no feasible f − f* and count as +inf in the quartiles.
    const auto curves = feasible_curves(runs, grid, tau, [floor](const auto& row, const BenchRun& r) {
      return std::max(row[1] - r.f_star, floor);
    });
    const Color c = series_color(i++);
    if (curves.empty()) {
      ax.message(algo + ": no traces in results.json");
      continue;
    }
    const auto q = series::quartiles_across(curves, std::numeric_limits<double>::infinity());
    const bool never = std::none_of(q.median.begin(), q.median.end(), [](double v) { return std::isfinite(v); });
    if (curves.size() > 1) ax.band(grid, q.q1, q.q3, c, 0.22);
    ax.line(grid, q.median, {c, 2.5, series_dashed(i - 1),
                             algo + " (" + std::to_string(curves.size()) + " runs" +
                                 (never ? "; never feasible in half of them)" : ")")});
    f.numbers.emplace_back("final median f − f*, " + algo,
                           std::isinf(q.median.back()) ? "no feasible point in half the runs" : format_number(q.median.back()));
  }
  if (!ax.has_data()) ax.message("no feasible point in any trace of " + problem);
  return f;
}

/// Safety and progress together (docs/SAFE_LEARNING.md): per algorithm, at
/// each evaluation count k of a grid, the median over runs of the best
/// feasible objective (robot: φ = −f) against the median of the unsafe
/// evaluations done by k; one curve per method, from the start at 0 unsafe.
ReportFigure safety_figure(const BenchData& b, const std::string& problem) {
  const bool robot = b.kind == "robot";
  const FigureOptions o = FigureOptions::grid(1200, 750);
  ReportFigure f{"bench_" + problem + "_safety.png",
                 "Problem " + problem + ": median best feasible " + std::string(robot ? "fitness φ" : "f") +
                     " against the median cumulative number of unsafe evaluations (a constraint value > 0, or a "
                     "rollout stopped early), one curve per algorithm; each point is one evaluation count, from the "
                     "first to the budget (a run without a feasible point yet counts as the worst).",
                 Figure(o), {}, {}};
  f.figure.title("Benchmark " + problem + " — progress against unsafe evaluations");
  Axes& ax = f.figure.at(0, 0);
  ax.xlabel("unsafe evaluations so far (median over runs)")
      .ylabel(robot ? "best feasible φ (median over runs)" : "best feasible f (median over runs)")
      .title("Up and to the left is better");
  double max_evals = 0;
  for (const auto& r : b.runs)
    if (r.problem == problem)
      for (const auto& row : r.trace)
        if (std::isfinite(row[0])) max_evals = std::max(max_evals, row[0]);
  const auto grid = series::linspace(1.0, max_evals > 1 ? max_evals : 2.0, 120);
  const double tau = trace_tolerance(b);
  const double worst = robot ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
  std::size_t i = 0;
  for (const auto& algo : b.algos) {
    const auto runs = runs_of(b, problem, algo);
    if (runs.empty()) continue;
    std::vector<std::vector<double>> progress, unsafe;
    for (const BenchRun* r : runs) {
      if (r->trace.empty() || !std::isfinite(r->trace.front()[3])) continue;
      std::vector<double> xs, ys, us;
      for (const auto& row : r->trace) {
        xs.push_back(row[0]);
        const bool feasible = std::isfinite(row[1]) && row[2] <= tau;
        ys.push_back(feasible ? (robot ? -row[1] : row[1]) : worst);
        us.push_back(row[3]);
      }
      progress.push_back(series::step_at(xs, ys, grid));
      unsafe.push_back(series::step_at(xs, us, grid));
    }
    const Color c = series_color(i++);
    if (progress.empty()) continue;
    const auto qp = series::quartiles_across(progress, worst);
    const auto qu = series::quartiles_across(unsafe, std::numeric_limits<double>::infinity());
    std::vector<double> x, y;
    for (std::size_t k = 0; k < grid.size(); ++k)
      if (std::isfinite(qp.median[k]) && std::isfinite(qu.median[k])) {
        x.push_back(qu.median[k]);
        y.push_back(qp.median[k]);
      }
    if (x.empty()) continue;
    ax.line(x, y, {c, 2.5, series_dashed(i - 1), algo + " (" + std::to_string(progress.size()) + " runs)"});
    f.numbers.emplace_back("at the budget, " + algo,
                           "median best " + format_number(y.back()) + " after a median of " + format_number(x.back()) +
                               " unsafe evaluations");
  }
  if (!ax.has_data()) ax.message("results.json: no trace with unsafe counts for " + problem);
  return f;
}

}  // namespace

std::vector<ReportFigure> bench_figures(const BenchData& bench) {
  std::vector<ReportFigure> out;
  for (const auto& problem : bench.problems) {
    out.push_back(metrics_figure(bench, problem));
    out.push_back(convergence_figure(bench, problem));
    out.push_back(safety_figure(bench, problem));
  }
  if (out.empty()) {
    const FigureOptions o = FigureOptions::grid(900, 500);
    ReportFigure f{"bench_empty.png", "The benchmark directory holds no runs.", Figure(o), {}, {}};
    f.figure.at(0, 0).title("Benchmark").message((bench.dir / "results.json").string() + ": no runs");
    f.problems.push_back("results.json: no runs");
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace safeprio::reports
