// The analytic benchmark (`safeprio bench analytic`): problems × methods ×
// repetitions under the paper's protocol (Sec. IV), metrics m1–m4, and the
// files of docs/FORMATS.md ("Benchmark directory").
//
// Protocol: every method starts from the same feasible point per problem (the
// published start, else feasible_start()'s projection), initial step =
// exploration × box width, the same evaluation budget.
//
// Judging: the benchmark does not take a method's word for its best point. It
// sees every point the method evaluates and keeps, by one rule for all
// methods, the best of them that is feasible within the feasibility tolerance
// τ: summed violation Σ_j max(0, g_j) <= τ (absolute; the quantity m2 reports).
// Default τ = 1e-8 (docs/BENCHMARKS.md gives the reasons: above the double
// round-off of every constraint of the suite at its optimum, below anything
// that could buy a success, since the most f can gain from a violation τ is
// about Σ λ_j τ <= 1.2e-4, under the success margin 1e-6·max(1, |f*|) on
// every problem). x_best, f_best, feasible, m1–m4 and the trace all refer to
// that judged point; the method's own reported best is kept beside it. Runs execute in
// parallel; each run's seed comes from (seed, problem name, method name, rep)
// only, and results are stored by run index, so the output is bitwise
// identical for any thread count. Only the wall-time fields differ between
// two executions.
#pragma once

#include "safeprio/optimize/metrics.hpp"
#include "safeprio/optimize/optimizer.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace safeprio::optimize {

struct BenchmarkConfig {
  std::vector<std::string> problems{"g07", "g09", "HB"};
  std::vector<std::string> algos{"cmaes-vanilla", "cmaes-adaptive", "cmaes11-constrained", "slsqp"};
  int reps = 40;
  long budget = 5000;         ///< evaluations per run
  double exploration = 0.1;   ///< initial step as a fraction of the box width
  int threads = 0;            ///< worker threads; 0 = all hardware threads
  std::uint64_t seed = 1;
  /// τ: a point counts as feasible when Σ_j max(0, g_j) <= τ (absolute).
  double feasibility_tolerance = 1e-8;
  /// Overrides the start of every method (only with a single problem); used to
  /// check how methods treat an infeasible start.
  std::optional<Eigen::VectorXd> start;
};

/// Throws std::invalid_argument naming the offending setting: unknown problem
/// or method, reps < 1, budget < 1, exploration not in (0, 1], threads < 0,
/// feasibility_tolerance not finite and >= 0,
/// duplicates, a start of the wrong size or outside the box or with several problems.
void validate(const BenchmarkConfig& config);

/// Seed of one run: a fixed mixing of (seed, problem, algo, rep); names enter
/// through their FNV-1a hash, so a run's seed does not depend on which other
/// problems or methods were selected.
std::uint64_t benchmark_run_seed(std::uint64_t seed, const std::string& problem, const std::string& algo,
                                 int rep);

struct BenchmarkRun {
  std::string problem, algo;
  int rep = 0;
  std::uint64_t seed = 0;
  /// The method's result, with x_best, f_best, feasible and violation replaced
  /// by the judged best (see "Judging" above).
  OptimizerResult result;
  /// What the method itself reported as its best (judged by its own rule).
  double reported_f_best = 0.0;
  bool reported_feasible = false;
  RunMetrics metrics;
  double f_star = 0.0;
  bool success = false;       ///< is_success(f_best, m2, f*, τ): m2 <= τ and f within 1e-6 relative
  double wall_s = 0.0;        ///< the run's wall time (the only nondeterministic field)
  /// Evaluations the method executed that were unsafe (Evaluation::unsafe:
  /// any g_j > 0 or NaN, tolerance 0, not τ), and their summed violation.
  long unsafe_evaluations = 0;
  double unsafe_violation = 0.0;
  double unsafe_fraction() const { return optimize::unsafe_fraction(unsafe_evaluations, result.evaluations); }
  std::vector<TracePoint> trace;  ///< one row per tell(), complete (thinned only when written)
};

struct BenchmarkResults {
  BenchmarkConfig config;
  std::vector<BenchmarkRun> runs;  ///< problem-major, then algo, then rep
  double wall_s = 0.0;             ///< whole benchmark
};

/// Runs the whole grid (validates first). A run that throws (e.g.
/// cmaes11-constrained refusing an infeasible start) aborts the benchmark:
/// the error of the lowest-index failed run is rethrown as
/// std::invalid_argument prefixed with "problem × algo rep k".
BenchmarkResults run_benchmark(const BenchmarkConfig& config);

struct BenchmarkSummaryRow {
  std::string problem, algo;
  int n = 0;
  double success_rate = 0.0;
  Quartiles m1, m2, m3, m4;
  /// Per-run unsafe fraction of the evaluations, and the pooled one
  /// (Σ unsafe / Σ evaluations over the runs).
  Quartiles unsafe_fraction;
  double unsafe_fraction_pooled = 0.0;
  double objective_evaluations_median = 0.0, constraint_evaluations_median = 0.0, wall_s_median = 0.0;
};
std::vector<BenchmarkSummaryRow> summarize(const BenchmarkResults& results);

/// The command line that reproduces these results (threads and output
/// directory left out: they do not change the results).
std::string reproducing_command(const BenchmarkConfig& config);

/// results.json content (docs/FORMATS.md); trace rows thinned to <= max_trace_rows.
nlohmann::json results_to_json(const BenchmarkResults& results, std::size_t max_trace_rows = 500);
std::string summary_csv(const std::vector<BenchmarkSummaryRow>& rows);
/// The summary.csv cells of the unsafe fraction (",q1,median,q3,pooled"),
/// before wall_s_median (the last column, the only nondeterministic one) in
/// both benchmarks' summary.csv.
std::string unsafe_csv_cells(const BenchmarkSummaryRow& row);
/// Widths of the summary tables' name columns (problem, algo): at least the
/// given ones, and two more than the longest name, so a long scenario or
/// method name never runs into the next column.
struct NameColumns {
  int problem = 0, algo = 0;
};
NameColumns name_columns(const std::vector<BenchmarkSummaryRow>& rows, NameColumns least);
/// Aligned human-readable table of the summary (medians and success rates).
std::string summary_table(const std::vector<BenchmarkSummaryRow>& rows);

/// Writes DIR/results.json and DIR/summary.csv (creating DIR); throws
/// std::invalid_argument naming the path when it cannot.
void write_benchmark(const std::filesystem::path& dir, const BenchmarkResults& results);

}  // namespace safeprio::optimize
