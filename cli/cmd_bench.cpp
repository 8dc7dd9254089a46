// `safeprio bench analytic`: the paper's comparison of constrained optimizers
// on analytic problems (Sec. IV), see optimize/benchmark_suite.hpp.
#include "bench_robot.hpp"
#include "command.hpp"
#include "options.hpp"

#include "safeprio/optimize/benchmark_suite.hpp"
#include "safeprio/reports/junit.hpp"
#include "safeprio/reports/report.hpp"

#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace safeprio::cli {
namespace {

struct BenchAnalyticOptions {
  optimize::BenchmarkConfig config;
  std::string start;  // comma-separated coordinates, empty = the problem's feasible start
  std::string out;
  bool no_report = false;
  std::string junit;
  double min_success = 0.0;
};

// One test case per problem × algorithm (docs/CI.md). It fails when
//  - a run's final best point is infeasible (summed violation m2 > τ): a
//    constrained optimizer that hands back an unsafe answer is broken,
//    whatever its objective; or
//  - the success rate (feasible and f − f* within 1e-6 relative) is below
//    --junit-min-success.
reports::JunitSuite junit_suite(const optimize::BenchmarkResults& results, double min_success) {
  reports::JunitSuite suite{"safeprio bench analytic", {}, {}};
  const double tau = results.config.feasibility_tolerance;
  for (const auto& row : optimize::summarize(results)) {
    int infeasible = 0;
    double wall = 0.0, worst_m2 = 0.0;
    for (const auto& run : results.runs) {
      if (run.problem != row.problem || run.algo != row.algo) continue;
      wall += run.wall_s;
      if (!(run.metrics.m2 <= tau)) ++infeasible;
      if (!(run.metrics.m2 <= worst_m2)) worst_m2 = run.metrics.m2;
    }
    std::ostringstream text;
    text << row.problem << " " << row.algo << ": success rate " << row.success_rate << " (" << row.n
         << " runs, required >= " << min_success << "), " << infeasible << " runs end infeasible (m2 > tau = " << tau
         << ", worst m2 " << worst_m2 << ")";
    std::string message;
    if (infeasible > 0) message = "FAIL " + text.str() + ": a final best point violates the constraints";
    else if (row.success_rate < min_success) message = "FAIL " + text.str() + ": success rate too low";
    suite.cases.push_back({"bench." + row.problem, row.algo, wall, !message.empty(), message, text.str()});
  }
  return suite;
}

Eigen::VectorXd parse_start(const std::string& text) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size())
      throw std::invalid_argument("bench: --start expects comma-separated numbers, got '" + item + "'");
    values.push_back(v);
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

RunFunction setup_bench(CLI::App& bench) {
  bench.require_subcommand(1);
  auto opts = std::make_shared<BenchAnalyticOptions>();
  CLI::App* analytic = bench.add_subcommand(
      "analytic", "Compare constrained optimizers on analytic problems with known optima (paper Sec. IV)");
  analytic->add_option("--problems", opts->config.problems, "Problems (g06,g07,g09,g10,HB,TR2,2.40,2.41)")
      ->delimiter(',')
      ->capture_default_str();
  analytic->add_option("--algos", opts->config.algos, "Optimizers by registry name")
      ->delimiter(',')
      ->capture_default_str();
  analytic->add_option("--reps", opts->config.reps, "Repetitions per problem and optimizer")
      ->check(positive_integer(std::numeric_limits<int>::max()))
      ->capture_default_str();
  analytic->add_option("--budget", opts->config.budget, "Evaluations per run (the CMA-ES methods need at least one generation, lambda; slsqp evaluates "
                     "at least its start)")
      ->check(positive_integer())
      ->capture_default_str();
  analytic->add_option("--exploration", opts->config.exploration, "Initial step as a fraction of the box width")
      ->check(finite_number(0.0, 1.0, true))
      ->capture_default_str();
  analytic->add_option("--threads", opts->config.threads, "Worker threads (0 = all); results do not depend on it")
      ->check(non_negative_integer(std::numeric_limits<int>::max()))
      ->capture_default_str();
  analytic->add_option("--seed", opts->config.seed, "Seed of the whole benchmark")
      ->check(seed_value())
      ->capture_default_str();
  analytic->add_option("--feasibility-tolerance", opts->config.feasibility_tolerance,
                       "A point counts as feasible when its summed violation sum_j max(0, g_j) is at most this "
                       "(absolute), for every method alike; see docs/BENCHMARKS.md")
      ->check(finite_number(0.0))
      ->capture_default_str();
  analytic->add_option("--start", opts->start,
                       "Start point x1,...,xn for every optimizer (one problem only; default: the problem's "
                       "published or found feasible start)");
  analytic->add_option("--out", opts->out, "Output directory (results.json, summary.csv)")->required();
  analytic->add_flag("--no-report", opts->no_report, "Do not render the PNG report");
  auto* junit = analytic->add_option("--junit", opts->junit,
                                     "Write a JUnit XML file: one test case per problem x algorithm, failing when a "
                                     "run ends infeasible or the success rate is below --junit-min-success");
  analytic->add_option("--junit-min-success", opts->min_success, "Success rate a JUnit test case requires")
      ->check(finite_number(0.0, 1.0))
      ->capture_default_str()
      ->needs(junit);

  const RunFunction robot = setup_bench_robot(bench);
  return [opts, robot, analytic] {
    if (!analytic->parsed()) return robot();
    optimize::BenchmarkConfig config = opts->config;
    if (!opts->start.empty()) config.start = parse_start(opts->start);
    config.threads = capped_threads(config.threads);
    const optimize::BenchmarkResults results = optimize::run_benchmark(config);
    optimize::write_benchmark(opts->out, results);
    std::cout << optimize::summary_table(optimize::summarize(results));
    std::cout << "feasible: summed violation <= " << config.feasibility_tolerance
              << " (absolute); success: feasible and f - f* <= 1e-6 max(1, |f*|)\n";
    std::cout << "wrote " << opts->out << "/results.json and summary.csv (" << results.runs.size() << " runs, "
              << results.wall_s << " s)\n";
    int status = kSuccess;
    if (!opts->junit.empty()) {
      const reports::JunitSuite suite = junit_suite(results, opts->min_success);
      reports::write_junit(opts->junit, {suite});
      int failed = 0;
      for (const auto& c : suite.cases) {
        if (c.failed) {
          std::cout << c.message << "\n";
          ++failed;
        }
      }
      std::cout << "wrote " << opts->junit << " (" << suite.cases.size() << " test cases, " << failed << " failed)\n";
      if (failed > 0) status = kCheckFailed;
    }
    if (!opts->no_report) {
      const auto files = reports::write_report(opts->out);
      std::cout << "report: " << files.size() << " files, " << opts->out << "/report.md" << "\n";
    }
    return status;
  };
}

const CommandRegistrar registrar{{"bench", "Benchmarks of the optimizers", setup_bench}};

}  // namespace
}  // namespace safeprio::cli
