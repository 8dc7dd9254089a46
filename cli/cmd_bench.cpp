// `safeprio bench analytic`: the paper's comparison of constrained optimizers
// on analytic problems (Sec. IV), see optimize/benchmark_suite.hpp.
#include "command.hpp"

#include "safeprio/optimize/benchmark_suite.hpp"
#include "safeprio/reports/report.hpp"

#include <iostream>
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
};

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
  analytic->add_option("--reps", opts->config.reps, "Repetitions per problem and optimizer")->capture_default_str();
  analytic->add_option("--budget", opts->config.budget, "Evaluations per run")->capture_default_str();
  analytic->add_option("--exploration", opts->config.exploration, "Initial step as a fraction of the box width")
      ->capture_default_str();
  analytic->add_option("--threads", opts->config.threads, "Worker threads (0 = all); results do not depend on it")
      ->capture_default_str();
  analytic->add_option("--seed", opts->config.seed, "Seed of the whole benchmark")->capture_default_str();
  analytic->add_option("--feasibility-tolerance", opts->config.feasibility_tolerance,
                       "A point counts as feasible when its summed violation sum_j max(0, g_j) is at most this "
                       "(absolute), for every method alike; see docs/BENCHMARKS.md")
      ->capture_default_str();
  analytic->add_option("--start", opts->start,
                       "Start point x1,...,xn for every optimizer (one problem only; default: the problem's "
                       "published or found feasible start)");
  analytic->add_option("--out", opts->out, "Output directory (results.json, summary.csv)")->required();
  analytic->add_flag("--no-report", opts->no_report, "Do not render the PNG report");

  return [opts] {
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
    if (!opts->no_report) {
      const auto files = reports::write_report(opts->out);
      std::cout << "report: " << files.size() << " files, " << opts->out << "/report.md" << "\n";
    }
    return int{kSuccess};
  };
}

const CommandRegistrar registrar{{"bench", "Benchmarks of the optimizers", setup_bench}};

}  // namespace
}  // namespace safeprio::cli
