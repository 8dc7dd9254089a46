#include "safeprio/optimize/benchmark_suite.hpp"

#include "safeprio/optimize/analytic_problems.hpp"
#include "safeprio/optimize/fork_join.hpp"
#include "safeprio/optimize/feasible_start.hpp"
#include "safeprio/optimize/json_number.hpp"
#include "safeprio/optimize/random.hpp"
#include "safeprio/optimize/text.hpp"

#include "optimizer_common.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <fstream>
#include <iomanip>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>

namespace safeprio::optimize {
namespace {

using nlohmann::json;

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ",") + item;
  return out;
}

void reject_duplicates(const std::vector<std::string>& names, const char* what) {
  std::set<std::string> seen;
  for (const auto& name : names) {
    if (!seen.insert(name).second) throw std::invalid_argument(std::string("bench: ") + what + " '" + name + "' is listed twice");
  }
}

std::uint64_t fnv1a(const std::string& text) {
  std::uint64_t hash = 14695981039346656037ull;
  for (unsigned char c : text) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  return hash;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string join_reasons(const std::vector<std::string>& reasons) {
  std::string out;
  for (const auto& r : reasons) out += (out.empty() ? "" : ";") + r;
  return out;
}

/// The benchmark's judge: forwards every evaluation of a run to the problem
/// and keeps the best point by the benchmark's feasibility rule.
class JudgedProblem final : public Problem {
 public:
  JudgedProblem(const Problem& inner, double feasibility_tolerance)
      : inner_(inner), best_(feasibility_tolerance) {}

  std::string name() const override { return inner_.name(); }
  int dimension() const override { return inner_.dimension(); }
  int constraint_count() const override { return inner_.constraint_count(); }
  Bounds bounds() const override { return inner_.bounds(); }
  std::optional<Eigen::VectorXd> optimum() const override { return inner_.optimum(); }
  std::optional<double> optimal_value() const override { return inner_.optimal_value(); }
  std::optional<Eigen::VectorXd> published_start() const override { return inner_.published_start(); }

  Evaluation evaluate(const Eigen::VectorXd& x, EvaluationMode mode) const override {
    Evaluation e = inner_.evaluate(x, mode);
    std::lock_guard lock(mutex_);
    best_.offer(x, e);
    if (e.unsafe()) {
      ++unsafe_;
      unsafe_violation_ += e.violation();
    }
    return e;
  }

  long unsafe_evaluations() const {
    std::lock_guard lock(mutex_);
    return unsafe_;
  }
  double unsafe_violation() const {
    std::lock_guard lock(mutex_);
    return unsafe_violation_;
  }

  detail::BestTracker best() const {
    std::lock_guard lock(mutex_);
    return best_;
  }

 private:
  const Problem& inner_;
  mutable std::mutex mutex_;
  mutable detail::BestTracker best_;
  mutable long unsafe_ = 0;
  mutable double unsafe_violation_ = 0.0;
};

BenchmarkRun run_one(const Problem& problem, const std::string& algo, int rep, const Eigen::VectorXd& x0,
                     const BenchmarkConfig& config) {
  BenchmarkRun run;
  run.problem = problem.name();
  run.algo = algo;
  run.rep = rep;
  run.seed = benchmark_run_seed(config.seed, run.problem, algo, rep);
  run.f_star = problem.optimal_value().value_or(std::numeric_limits<double>::quiet_NaN());

  OptimizerSettings settings;
  settings.bounds = problem.bounds();
  settings.x0 = x0;
  settings.initial_step = config.exploration * settings.bounds.width();
  settings.constraint_count = problem.constraint_count();
  settings.seed = run.seed;
  settings.max_evaluations = config.budget;

  const auto start = std::chrono::steady_clock::now();
  auto optimizer = make_optimizer(algo, settings);
  run.trace.reserve(static_cast<std::size_t>(config.budget));
  const JudgedProblem judged(problem, config.feasibility_tolerance);
  run.result = optimize::run(*optimizer, judged, [&run, &judged](const Optimizer& o) {
    const detail::BestTracker best = judged.best();
    run.trace.push_back({o.result().evaluations, best.f(), best.violation(), judged.unsafe_evaluations()});
  });
  run.wall_s = seconds_since(start);
  run.reported_f_best = run.result.f_best;
  run.reported_feasible = run.result.feasible;
  judged.best().fill(run.result);
  run.unsafe_evaluations = judged.unsafe_evaluations();
  run.unsafe_violation = judged.unsafe_violation();
  run.metrics = compute_metrics(problem, run.result, run.trace);
  run.success = is_success(run.result.f_best, run.metrics.m2, run.f_star, config.feasibility_tolerance);
  return run;
}

double median_of(const std::vector<const BenchmarkRun*>& runs, double (*field)(const BenchmarkRun&)) {
  std::vector<double> values;
  for (const BenchmarkRun* r : runs) values.push_back(field(*r));
  return quartiles(std::move(values)).median;
}

}  // namespace

void validate(const BenchmarkConfig& config) {
  if (config.reps < 1) throw std::invalid_argument("bench: --reps must be >= 1, got " + std::to_string(config.reps));
  if (config.budget < 1)
    throw std::invalid_argument("bench: --budget must be >= 1 evaluation, got " + std::to_string(config.budget));
  if (!(config.exploration > 0.0 && config.exploration <= 1.0))
    throw std::invalid_argument("bench: --exploration must be in (0, 1], got " + format_number(config.exploration, 10));
  if (!(std::isfinite(config.feasibility_tolerance) && config.feasibility_tolerance >= 0.0))
    throw std::invalid_argument("bench: --feasibility-tolerance must be finite and >= 0, got " +
                                format_number(config.feasibility_tolerance, 10));
  if (config.threads < 0) throw std::invalid_argument("bench: --threads must be >= 0 (0 = all)");
  if (config.problems.empty()) throw std::invalid_argument("bench: --problems is empty");
  if (config.algos.empty()) throw std::invalid_argument("bench: --algos is empty");
  reject_duplicates(config.problems, "problem");
  reject_duplicates(config.algos, "algorithm");
  for (const auto& p : config.problems) make_analytic_problem(p);  // throws listing the known names
  const auto known = optimizer_names();
  for (const auto& a : config.algos) {
    if (std::find(known.begin(), known.end(), a) == known.end())
      throw std::invalid_argument("bench: unknown algorithm '" + a + "' (known: " + join(known) + ")");
  }
  if (config.start) {
    if (config.problems.size() != 1) throw std::invalid_argument("bench: --start needs exactly one problem");
    const auto p = make_analytic_problem(config.problems.front());
    if (config.start->size() != p->dimension())
      throw std::invalid_argument("bench: --start has " + std::to_string(config.start->size()) +
                                  " coordinates, problem " + p->name() + " has dimension " +
                                  std::to_string(p->dimension()));
    if (!p->bounds().contains(*config.start))
      throw std::invalid_argument("bench: --start lies outside the box of problem " + p->name());
  }
}

std::uint64_t benchmark_run_seed(std::uint64_t seed, const std::string& problem, const std::string& algo, int rep) {
  std::uint64_t state = seed;
  state = splitmix64_next(state) ^ fnv1a(problem);
  state = splitmix64_next(state) ^ fnv1a(algo);
  state = splitmix64_next(state) ^ static_cast<std::uint64_t>(rep);
  return splitmix64_next(state);
}

BenchmarkResults run_benchmark(const BenchmarkConfig& config) {
  validate(config);
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::unique_ptr<Problem>> problems;
  std::vector<Eigen::VectorXd> starts;
  for (const auto& name : config.problems) {
    problems.push_back(make_analytic_problem(name));
    starts.push_back(config.start ? *config.start : feasible_start(*problems.back()));
  }
  const std::size_t per_problem = config.algos.size() * static_cast<std::size_t>(config.reps);
  const std::size_t total = problems.size() * per_problem;

  BenchmarkResults results;
  results.config = config;
  results.runs.resize(total);
  std::vector<std::exception_ptr> errors(total);
  // Lowest failing run index so far. Runs above it are skipped, runs below it
  // still execute, so the error reported (the lowest index) is independent of
  // scheduling and thread count.
  std::atomic<std::size_t> first_failed{total};
  // Each index writes only its own slot: the outcome is independent of scheduling.
  auto body = [&](std::size_t index) {
    if (index > first_failed.load(std::memory_order_relaxed)) return;
    const std::size_t p = index / per_problem;
    const std::size_t a = (index % per_problem) / static_cast<std::size_t>(config.reps);
    const int rep = static_cast<int>(index % static_cast<std::size_t>(config.reps));
    try {
      results.runs[index] = run_one(*problems[p], config.algos[a], rep, starts[p], config);
    } catch (...) {
      errors[index] = std::current_exception();
      std::size_t current = first_failed.load();
      while (index < current && !first_failed.compare_exchange_weak(current, index)) {
      }
    }
  };
  tbb::task_arena arena(config.threads > 0 ? config.threads : tbb::task_arena::automatic);
  ForkJoin edges;
  arena.execute(edges.task([&] {
    const auto chunk = [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) body(i);
    };
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, total, 1), edges.task(chunk));
  }));
  edges.join();
  for (std::size_t index = 0; index < total; ++index) {
    if (!errors[index]) continue;
    const std::size_t p = index / per_problem;
    const std::size_t a = (index % per_problem) / static_cast<std::size_t>(config.reps);
    const std::string where = config.problems[p] + " x " + config.algos[a] + " rep " +
                              std::to_string(index % static_cast<std::size_t>(config.reps)) + ": ";
    try {
      std::rethrow_exception(errors[index]);
    } catch (const std::exception& e) {
      throw std::invalid_argument(where + e.what());
    }
  }
  results.wall_s = seconds_since(start);
  return results;
}

std::vector<BenchmarkSummaryRow> summarize(const BenchmarkResults& results) {
  std::vector<BenchmarkSummaryRow> rows;
  for (const auto& problem : results.config.problems) {
    for (const auto& algo : results.config.algos) {
      std::vector<const BenchmarkRun*> runs;
      for (const auto& r : results.runs) {
        if (r.problem == problem && r.algo == algo) runs.push_back(&r);
      }
      BenchmarkSummaryRow row;
      row.problem = problem;
      row.algo = algo;
      row.n = static_cast<int>(runs.size());
      int successes = 0;
      std::vector<double> m1, m2, m3, m4, unsafe;
      long unsafe_total = 0, evaluations_total = 0;
      for (const BenchmarkRun* r : runs) {
        unsafe.push_back(r->unsafe_fraction());
        unsafe_total += r->unsafe_evaluations;
        evaluations_total += r->result.evaluations;
        successes += r->success ? 1 : 0;
        m1.push_back(r->metrics.m1);
        m2.push_back(r->metrics.m2);
        m3.push_back(static_cast<double>(r->metrics.m3));
        m4.push_back(r->metrics.m4);
      }
      row.success_rate = runs.empty() ? 0.0 : static_cast<double>(successes) / static_cast<double>(runs.size());
      row.m1 = quartiles(m1);
      row.m2 = quartiles(m2);
      row.m3 = quartiles(m3);
      row.m4 = quartiles(m4);
      row.unsafe_fraction = quartiles(unsafe);
      row.unsafe_fraction_pooled = optimize::unsafe_fraction(unsafe_total, evaluations_total);
      row.objective_evaluations_median =
          median_of(runs, [](const BenchmarkRun& r) { return static_cast<double>(r.result.objective_evaluations); });
      row.constraint_evaluations_median =
          median_of(runs, [](const BenchmarkRun& r) { return static_cast<double>(r.result.constraint_evaluations); });
      row.wall_s_median = median_of(runs, [](const BenchmarkRun& r) { return r.wall_s; });
      rows.push_back(std::move(row));
    }
  }
  return rows;
}

std::string reproducing_command(const BenchmarkConfig& c) {
  std::ostringstream out;
  out << "safeprio bench analytic --problems " << join(c.problems) << " --algos " << join(c.algos) << " --reps "
      << c.reps << " --budget " << c.budget << " --exploration " << format_number(c.exploration, 10) << " --seed "
      << c.seed << " --feasibility-tolerance " << format_number(c.feasibility_tolerance, 10);
  if (c.start) {
    out << " --start ";
    for (Eigen::Index i = 0; i < c.start->size(); ++i) out << (i ? "," : "") << format_number((*c.start)[i], 10);
  }
  return out.str();
}

json results_to_json(const BenchmarkResults& results, std::size_t max_trace_rows) {
  const BenchmarkConfig& c = results.config;
  json runs = json::array();
  for (const auto& r : results.runs) {
    json trace = json::array();
    const std::size_t rows = r.trace.size();
    const std::size_t keep = std::min(rows, std::max<std::size_t>(max_trace_rows, 2));
    std::size_t last = std::numeric_limits<std::size_t>::max();
    for (std::size_t k = 0; k < keep; ++k) {
      // Evenly spaced rows, always including the first and the last.
      const std::size_t i = keep == 1 ? 0 : k * (rows - 1) / (keep - 1);
      if (i == last) continue;
      last = i;
      trace.push_back({r.trace[i].evaluations, number_or_null(r.trace[i].f_best), number_or_null(r.trace[i].violation),
                       r.trace[i].unsafe});
    }
    runs.push_back({{"problem", r.problem},
                    {"algo", r.algo},
                    {"rep", r.rep},
                    {"seed", r.seed},
                    {"m1", number_or_null(r.metrics.m1)},
                    {"m2", number_or_null(r.metrics.m2)},
                    {"m3", r.metrics.m3},
                    {"m4", number_or_null(r.metrics.m4)},
                    {"f_best", number_or_null(r.result.f_best)},
                    {"reported_f_best", number_or_null(r.reported_f_best)},
                    {"reported_feasible", r.reported_feasible},
                    {"f_star", number_or_null(r.f_star)},
                    {"x_best", numbers_or_null(r.result.x_best)},
                    {"objective_evaluations", r.result.objective_evaluations},
                    {"constraint_evaluations", r.result.constraint_evaluations},
                    {"evaluations", r.result.evaluations},
                    {"unsafe_evaluations", r.unsafe_evaluations},
                    {"unsafe_fraction", number_or_null(r.unsafe_fraction())},
                    {"unsafe_violation", number_or_null(r.unsafe_violation)},
                    {"iterations", r.result.iterations},
                    {"feasible", r.result.feasible},
                    {"success", r.success},
                    {"stop_reason", join_reasons(r.result.stop_reasons)},
                    {"wall_s", r.wall_s},
                    {"trace", trace}});
  }
  return {{"version", 1},
          {"command", reproducing_command(c)},
          {"problems", c.problems},
          {"algos", c.algos},
          {"reps", c.reps},
          {"budget", c.budget},
          {"exploration", c.exploration},
          {"seed", c.seed},
          {"success_tolerance", 1e-6},
          {"feasibility_tolerance", c.feasibility_tolerance},
          {"wall_s", results.wall_s},
          {"runs", runs}};
}

std::string summary_csv(const std::vector<BenchmarkSummaryRow>& rows) {
  std::ostringstream out;
  out << "problem,algo,n,success_rate,m1_q1,m1_median,m1_q3,m2_q1,m2_median,m2_q3,m3_q1,m3_median,m3_q3,"
         "m4_q1,m4_median,m4_q3,objective_evaluations_median,constraint_evaluations_median,"
         "unsafe_fraction_q1,unsafe_fraction_median,unsafe_fraction_q3,unsafe_fraction_pooled,wall_s_median\n";
  for (const auto& r : rows) {
    out << r.problem << ',' << r.algo << ',' << r.n << ',' << format_number(r.success_rate, 10);
    for (const Quartiles& q : {r.m1, r.m2, r.m3, r.m4})
      out << ',' << format_number(q.q1, 10) << ',' << format_number(q.median, 10) << ',' << format_number(q.q3, 10);
    out << ',' << format_number(r.objective_evaluations_median, 10) << ','
        << format_number(r.constraint_evaluations_median, 10) << unsafe_csv_cells(r) << ','
        << format_number(r.wall_s_median, 10) << '\n';
  }
  return out.str();
}

std::string unsafe_csv_cells(const BenchmarkSummaryRow& r) {
  return ',' + format_number(r.unsafe_fraction.q1, 10) + ',' + format_number(r.unsafe_fraction.median, 10) + ',' +
         format_number(r.unsafe_fraction.q3, 10) + ',' + format_number(r.unsafe_fraction_pooled, 10);
}

NameColumns name_columns(const std::vector<BenchmarkSummaryRow>& rows, NameColumns least) {
  for (const auto& r : rows) {
    least.problem = std::max(least.problem, static_cast<int>(r.problem.size()) + 2);
    least.algo = std::max(least.algo, static_cast<int>(r.algo.size()) + 2);
  }
  return least;
}

std::string summary_table(const std::vector<BenchmarkSummaryRow>& rows) {
  const NameColumns w = name_columns(rows, {6, 21});
  std::ostringstream out;
  out << std::left << std::setw(w.problem) << "prob" << std::setw(w.algo) << "algo" << std::right << std::setw(9) << "success"
      << std::setw(11) << "m1 med" << std::setw(11) << "m2 med" << std::setw(8) << "m3 med" << std::setw(15)
      << "m4 med" << std::setw(9) << "f-evals" << std::setw(9) << "g-evals" << std::setw(10) << "wall ms"
      << std::setw(9) << "unsafe" << '\n';
  for (const auto& r : rows) {
    const int successes = static_cast<int>(std::lround(r.success_rate * r.n));
    out << std::left << std::setw(w.problem) << r.problem << std::setw(w.algo) << r.algo << std::right << std::setw(9)
        << (std::to_string(successes) + "/" + std::to_string(r.n)) << std::setw(11) << format_cell(r.m1.median, 3)
        << std::setw(11) << format_cell(r.m2.median, 3) << std::setw(8) << format_cell(r.m3.median, 6)
        << std::setw(15) << format_cell(r.m4.median, 10) << std::setw(9)
        << format_cell(r.objective_evaluations_median, 6) << std::setw(9)
        << format_cell(r.constraint_evaluations_median, 6) << std::setw(10) << format_cell(1e3 * r.wall_s_median, 3)
        << std::setw(8) << format_cell(100.0 * r.unsafe_fraction_pooled, 3) << '%' << '\n';
  }
  return out.str();
}

void write_benchmark(const std::filesystem::path& dir, const BenchmarkResults& results) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::invalid_argument("bench: cannot create output directory " + dir.string() + ": " + ec.message());
  write_text(dir / "results.json", results_to_json(results).dump(1) + "\n");
  write_text(dir / "summary.csv", summary_csv(summarize(results)));
}

}  // namespace safeprio::optimize
