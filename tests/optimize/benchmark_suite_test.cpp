// The benchmark runner: validation, seeds, thread-count independence, the
// metrics it records and the files it writes.
#include "safeprio/optimize/benchmark_suite.hpp"
#include "safeprio/optimize/text.hpp"

#include "safeprio/optimize/analytic_problems.hpp"
#include "safeprio/optimize/feasible_start.hpp"

#include "common/json_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>

namespace safeprio::optimize {
namespace {

BenchmarkConfig small_config() {
  BenchmarkConfig c;
  c.problems = {"TR2", "g09"};
  c.algos = {"cmaes11-constrained", "slsqp"};
  c.reps = 3;
  c.budget = 600;
  c.seed = 42;
  return c;
}

void expect_invalid(const BenchmarkConfig& c, const std::string& needle) {
  try {
    validate(c);
    ADD_FAILURE() << "expected std::invalid_argument mentioning '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(BenchmarkSuite, DefaultsFollowThePaper) {
  const BenchmarkConfig c;
  EXPECT_EQ(c.problems, (std::vector<std::string>{"g07", "g09", "HB"}));
  EXPECT_EQ(c.algos, (std::vector<std::string>{"cmaes-vanilla", "cmaes-adaptive", "cmaes11-constrained", "slsqp"}));
  EXPECT_EQ(c.reps, 40);
  EXPECT_EQ(c.budget, 5000);
  EXPECT_EQ(c.exploration, 0.1);
}

TEST(BenchmarkSuite, ValidationNamesTheProblem) {
  BenchmarkConfig c = small_config();
  c.problems = {"g07", "g99"};
  expect_invalid(c, "g99");
  c = small_config();
  c.algos = {"cmaes11-constrained", "simplex"};
  expect_invalid(c, "simplex");
  c = small_config();
  c.reps = 0;
  expect_invalid(c, "--reps");
  c = small_config();
  c.budget = 0;
  expect_invalid(c, "--budget");
  c.budget = -5;
  expect_invalid(c, "--budget");
  c = small_config();
  c.exploration = 0.0;
  expect_invalid(c, "--exploration");
  c = small_config();
  c.problems = {"TR2", "TR2"};
  expect_invalid(c, "twice");
  c = small_config();
  c.start = Eigen::Vector2d(1.0, 1.0);
  expect_invalid(c, "exactly one problem");
  c.problems = {"TR2"};
  c.start = Eigen::Vector3d(1.0, 1.0, 1.0);
  expect_invalid(c, "dimension 2");
  c.start = Eigen::Vector2d(1.0, 1e3);
  expect_invalid(c, "outside the box");
  c.start = Eigen::Vector2d(1.0, 1.0);
  EXPECT_NO_THROW(validate(c));
}

TEST(BenchmarkSuite, RunSeedsMixEveryComponent) {
  const std::uint64_t s = benchmark_run_seed(1, "g07", "slsqp", 0);
  EXPECT_EQ(s, benchmark_run_seed(1, "g07", "slsqp", 0));
  EXPECT_NE(s, benchmark_run_seed(2, "g07", "slsqp", 0));
  EXPECT_NE(s, benchmark_run_seed(1, "g09", "slsqp", 0));
  EXPECT_NE(s, benchmark_run_seed(1, "g07", "cmaes", 0));
  EXPECT_NE(s, benchmark_run_seed(1, "g07", "slsqp", 1));
  // Swapping the roles of the names must not collide either.
  EXPECT_NE(benchmark_run_seed(1, "a", "b", 0), benchmark_run_seed(1, "b", "a", 0));
}

TEST(BenchmarkSuite, ResultsAreIdenticalForAnyThreadCount) {
  BenchmarkConfig one = small_config();
  one.threads = 1;
  BenchmarkConfig two = small_config();
  two.threads = 2;
  nlohmann::json a = results_to_json(run_benchmark(one));
  nlohmann::json b = results_to_json(run_benchmark(two));
  safeprio::test::strip_wall_time(a);
  safeprio::test::strip_wall_time(b);
  EXPECT_EQ(a.dump(), b.dump());
  // And a different seed changes the stochastic method's runs.
  BenchmarkConfig other = small_config();
  other.seed = 43;
  other.algos = {"cmaes11-constrained"};
  one.algos = {"cmaes11-constrained"};
  EXPECT_NE(run_benchmark(other).runs[0].result.x_best, run_benchmark(one).runs[0].result.x_best);
}

TEST(BenchmarkSuite, RecordsTheMetricsOfEachRun) {
  const BenchmarkResults results = run_benchmark(small_config());
  ASSERT_EQ(results.runs.size(), 2u * 2u * 3u);
  for (std::size_t i = 0; i < results.runs.size(); ++i) {
    const BenchmarkRun& r = results.runs[i];
    // Problem-major, then algorithm, then repetition.
    EXPECT_EQ(r.problem, small_config().problems[i / 6]);
    EXPECT_EQ(r.algo, small_config().algos[(i / 3) % 2]);
    EXPECT_EQ(r.rep, static_cast<int>(i % 3));
    EXPECT_EQ(r.seed, benchmark_run_seed(42, r.problem, r.algo, r.rep));
    const auto p = make_analytic_problem(r.problem);
    const Evaluation e = p->evaluate(r.result.x_best, EvaluationMode::kFull);
    EXPECT_DOUBLE_EQ(r.metrics.m1, (r.result.x_best - *p->optimum()).norm());
    EXPECT_EQ(r.metrics.m2, e.violation());
    EXPECT_EQ(r.metrics.m4, r.result.f_best);
    EXPECT_EQ(r.f_star, *p->optimal_value());
    EXPECT_EQ(r.result.feasible, e.violation() <= 1e-8);
    EXPECT_EQ(r.success, e.violation() <= 1e-8 && r.result.f_best - r.f_star <= 1e-6 * std::max(1.0, std::abs(r.f_star)));
    EXPECT_LE(r.result.evaluations, 600);
    ASSERT_FALSE(r.trace.empty());
    EXPECT_EQ(r.trace.back().evaluations, r.result.evaluations);
    EXPECT_EQ(r.trace.back().f_best, r.result.f_best);
    for (std::size_t k = 1; k < r.trace.size(); ++k) EXPECT_GT(r.trace[k].evaluations, r.trace[k - 1].evaluations);
    EXPECT_EQ(r.metrics.m3, settling_step(r.trace));
    EXPECT_GE(r.wall_s, 0.0);
  }
  // SLSQP is deterministic: its three repetitions agree exactly.
  EXPECT_EQ(results.runs[3].result.x_best, results.runs[5].result.x_best);
}

// A method that evaluates one batch, reports what tell() put in result_ and stops.
class OneBatchMethod : public Optimizer {
 public:
  std::vector<std::string> stop() const override {
    return result_.evaluations > 0 ? std::vector<std::string>{"done"} : std::vector<std::string>{};
  }
  OptimizerResult result() const override {
    OptimizerResult r = result_;
    r.stop_reasons = stop();
    return r;
  }
  nlohmann::json state() const override { return nlohmann::json::object(); }
  void set_state(const nlohmann::json&) override {}

 protected:
  OptimizerResult result_;
};

// A method that records the settings it was built with, evaluates x0 once and stops.
class SettingsRecorder final : public OneBatchMethod {
 public:
  static std::vector<OptimizerSettings>& seen() {
    static std::vector<OptimizerSettings> all;
    return all;
  }
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  explicit SettingsRecorder(const OptimizerSettings& s) : x0_(s.x0) {
    std::lock_guard lock(mutex());
    seen().push_back(s);
  }
  std::string name() const override { return "settings-recorder"; }
  std::vector<Eigen::VectorXd> ask() override { return {x0_}; }
  void tell(const std::vector<Eigen::VectorXd>&, const std::vector<Evaluation>& e) override {
    result_.x_best = x0_;
    result_.f_best = e[0].f;
    result_.feasible = e[0].feasible();
    result_.violation = e[0].violation();
    result_.evaluations = result_.objective_evaluations = result_.constraint_evaluations = 1;
    result_.iterations = 1;
  }

 private:
  Eigen::VectorXd x0_;
};

TEST(BenchmarkSuite, EveryMethodGetsTheSameStartStepBudgetAndItsOwnSeed) {
  register_optimizer("settings-recorder", [](const OptimizerSettings& s) { return std::make_unique<SettingsRecorder>(s); });
  SettingsRecorder::seen().clear();
  BenchmarkConfig c;
  c.problems = {"g10", "HB"};  // a found start and a published one
  c.algos = {"settings-recorder"};
  c.reps = 3;
  c.budget = 1234;
  c.exploration = 0.25;
  c.seed = 9;
  c.threads = 2;
  const BenchmarkResults results = run_benchmark(c);
  ASSERT_EQ(SettingsRecorder::seen().size(), 6u);
  for (const auto& s : SettingsRecorder::seen()) {
    const auto p = make_analytic_problem(s.x0.size() == 8 ? "g10" : "HB");
    EXPECT_EQ(s.x0, feasible_start(*p));
    EXPECT_EQ(s.initial_step, 0.25 * p->bounds().width());
    EXPECT_EQ(s.bounds.lower, p->bounds().lower);
    EXPECT_EQ(s.max_evaluations, 1234);
    EXPECT_EQ(s.constraint_count, p->constraint_count());
    bool matches_a_run = false;
    for (const auto& r : results.runs) matches_a_run = matches_a_run || (r.seed == s.seed && r.problem == p->name());
    EXPECT_TRUE(matches_a_run);
  }
  // The start is feasible, so one evaluation of it is already a feasible best.
  for (const auto& r : results.runs) {
    EXPECT_TRUE(r.result.feasible);
    EXPECT_EQ(r.metrics.m2, 0.0);
    EXPECT_EQ(r.metrics.m3, 1);
  }
}

// A method that evaluates three fixed points of TR2 (g = 2 − x1 − x2) in one
// batch and reports the first, the only one with g <= 0 exactly.
class ThreePointMethod final : public OneBatchMethod {
 public:
  static std::vector<Eigen::VectorXd> points() {
    return {Eigen::Vector2d(1.5, 1.5),                        // g = −1, f = 4.5
            Eigen::Vector2d(1.0 - 2.5e-9, 1.0 - 2.5e-9),      // g = 5e-9, f ≈ 2 − 1e-8
            Eigen::Vector2d(1.0 - 1e-8, 1.0 - 1e-8)};         // g = 2e-8, f ≈ 2 − 4e-8
  }
  std::string name() const override { return "three-point"; }
  std::vector<Eigen::VectorXd> ask() override { return points(); }
  void tell(const std::vector<Eigen::VectorXd>& x, const std::vector<Evaluation>& e) override {
    result_.x_best = x[0];
    result_.f_best = e[0].f;
    result_.feasible = true;
    result_.violation = 0.0;
    result_.evaluations = result_.objective_evaluations = result_.constraint_evaluations = 3;
    result_.iterations = 1;
  }
};

TEST(BenchmarkSuite, JudgesEveryEvaluatedPointByTheFeasibilityTolerance) {
  register_optimizer("three-point", [](const OptimizerSettings&) { return std::make_unique<ThreePointMethod>(); });
  BenchmarkConfig c;
  c.problems = {"TR2"};
  c.algos = {"three-point"};
  c.reps = 1;
  const auto p = make_analytic_problem("TR2");
  const auto pts = ThreePointMethod::points();
  {
    // τ = 1e-8: the second point (violation 5e-9) is the best feasible one,
    // the third (2e-8) is not feasible; the method's own pick is kept beside.
    const BenchmarkRun r = run_benchmark(c).runs.at(0);
    EXPECT_EQ(r.result.x_best, pts[1]);
    EXPECT_EQ(r.result.f_best, p->evaluate(pts[1], EvaluationMode::kFull).f);
    EXPECT_TRUE(r.result.feasible);
    EXPECT_EQ(r.metrics.m2, p->evaluate(pts[1], EvaluationMode::kFull).violation());
    EXPECT_GT(r.metrics.m2, 0.0);
    EXPECT_LE(r.metrics.m2, 1e-8);
    EXPECT_TRUE(r.success);
    EXPECT_EQ(r.reported_f_best, 4.5);
    EXPECT_TRUE(r.reported_feasible);
    ASSERT_EQ(r.trace.size(), 1u);
    EXPECT_EQ(r.trace[0].f_best, r.result.f_best);
    EXPECT_EQ(r.trace[0].violation, r.metrics.m2);
  }
  {
    // τ = 0: only g <= 0 counts, and 4.5 is far from f* = 2.
    c.feasibility_tolerance = 0.0;
    const BenchmarkRun r = run_benchmark(c).runs.at(0);
    EXPECT_EQ(r.result.x_best, pts[0]);
    EXPECT_EQ(r.metrics.m2, 0.0);
    EXPECT_FALSE(r.success);
  }
  {
    // τ = 1e-7 admits the third point too, and it is the better one.
    c.feasibility_tolerance = 1e-7;
    EXPECT_EQ(run_benchmark(c).runs.at(0).result.x_best, pts[2]);
  }
  c.feasibility_tolerance = -1e-9;
  expect_invalid(c, "--feasibility-tolerance");
  c.feasibility_tolerance = std::numeric_limits<double>::quiet_NaN();
  expect_invalid(c, "--feasibility-tolerance");
}

// SLSQP walks g06's two active constraints from just outside (about 3e-9):
// judged by τ = 1e-8 it reaches f*, and the judged point is never worse than
// the one the method picks by its own strict rule.
TEST(BenchmarkSuite, SlsqpReachesTheOptimumOfG06WithinTheTolerance) {
  BenchmarkConfig c;
  c.problems = {"g06"};
  c.algos = {"slsqp"};
  c.reps = 1;
  const BenchmarkRun r = run_benchmark(c).runs.at(0);
  const auto p = make_analytic_problem("g06");
  EXPECT_TRUE(r.success) << "f_best " << r.result.f_best << ", m2 " << r.metrics.m2;
  EXPECT_NEAR(r.result.f_best, *p->optimal_value(), 1e-6 * std::abs(*p->optimal_value()));
  EXPECT_LE(r.metrics.m2, 1e-8);
  EXPECT_LE(r.result.f_best, r.reported_f_best);
}

TEST(BenchmarkSuite, InfeasibleStartIsRefusedByCmaes11Constrained) {
  BenchmarkConfig c;
  c.problems = {"TR2"};
  c.algos = {"cmaes11-constrained"};
  c.reps = 2;
  c.budget = 100;
  c.start = Eigen::Vector2d(0.0, 0.0);  // g = 2 − x1 − x2 = 2 > 0
  try {
    run_benchmark(c);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("TR2 x cmaes11-constrained rep 0"), std::string::npos) << what;
  }
}

TEST(BenchmarkSuite, SummaryAndFilesFollowTheFormat) {
  BenchmarkResults results;
  results.config = small_config();
  results.config.problems = {"TR2"};
  results.config.algos = {"slsqp"};
  for (int rep = 0; rep < 4; ++rep) {
    BenchmarkRun r;
    r.problem = "TR2";
    r.algo = "slsqp";
    r.rep = rep;
    r.metrics = {1.0 * rep, 0.0, 10L * rep, 2.0 + rep};
    r.result.x_best = Eigen::Vector2d(1.0, 1.0);
    r.result.objective_evaluations = 100 + rep;
    r.result.constraint_evaluations = 200;
    r.success = rep % 2 == 0;
    for (long k = 1; k <= 12; ++k) r.trace.push_back({k, 10.0 / static_cast<double>(k), 0.0});
    results.runs.push_back(r);
  }
  const auto rows = summarize(results);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].n, 4);
  EXPECT_DOUBLE_EQ(rows[0].success_rate, 0.5);
  EXPECT_DOUBLE_EQ(rows[0].m1.median, 1.5);   // 0 1 2 3
  EXPECT_DOUBLE_EQ(rows[0].m3.q3, 22.5);      // 0 10 20 30 at h = 2.25
  EXPECT_DOUBLE_EQ(rows[0].m4.q1, 2.75);      // 2 3 4 5 at h = 0.75
  EXPECT_DOUBLE_EQ(rows[0].objective_evaluations_median, 101.5);

  const std::string csv = summary_csv(rows);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "problem,algo,n,success_rate,m1_q1,m1_median,m1_q3,m2_q1,m2_median,m2_q3,m3_q1,m3_median,m3_q3,"
            "m4_q1,m4_median,m4_q3,objective_evaluations_median,constraint_evaluations_median,"
            "unsafe_fraction_q1,unsafe_fraction_median,unsafe_fraction_q3,unsafe_fraction_pooled,wall_s_median");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 2);

  const nlohmann::json j = results_to_json(results, 5);
  EXPECT_EQ(j["feasibility_tolerance"], 1e-8);
  EXPECT_NE(j["command"].get<std::string>().find("--feasibility-tolerance 1e-08"), std::string::npos);
  for (const char* key : {"version", "command", "problems", "algos", "reps", "budget", "exploration", "seed",
                          "success_tolerance", "feasibility_tolerance", "runs"})
    EXPECT_TRUE(j.contains(key)) << key;
  const auto& run = j["runs"][0];
  for (const char* key : {"problem", "algo", "rep", "seed", "m1", "m2", "m3", "m4", "f_best", "f_star", "x_best",
                          "objective_evaluations", "constraint_evaluations", "evaluations", "iterations",
                          "feasible", "reported_f_best", "reported_feasible", "success", "stop_reason", "wall_s",
                          "unsafe_evaluations", "unsafe_fraction", "unsafe_violation", "trace"})
    EXPECT_TRUE(run.contains(key)) << key;
  // Thinned to 5 evenly spaced rows of 12, keeping the first and the last.
  ASSERT_EQ(run["trace"].size(), 5u);
  EXPECT_EQ(run["trace"][0][0], 1);
  EXPECT_EQ(run["trace"][4][0], 12);
  EXPECT_EQ(run["trace"][2][0], 6);  // index 2·11/4 = 5
  EXPECT_TRUE(run["f_best"].is_null());  // NaN is written as null

  const auto dir = std::filesystem::path(SAFEPRIO_BINARY_DIR) / "test-output" / "benchmark_suite_test";
  std::filesystem::remove_all(dir);
  write_benchmark(dir, results);
  std::ifstream json_file(dir / "results.json");
  EXPECT_EQ(nlohmann::json::parse(json_file), results_to_json(results));
  std::ifstream csv_file(dir / "summary.csv");
  std::stringstream csv_text;
  csv_text << csv_file.rdbuf();
  EXPECT_EQ(csv_text.str(), csv);
  EXPECT_NE(summary_table(rows).find("2/4"), std::string::npos);
}

// A cell without a value (no run found a feasible point) reads n/a, never nan.
TEST(BenchmarkSuite, SummaryTablePrintsNaForMissingMetrics) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  BenchmarkSummaryRow row;
  row.problem = "g07";
  row.algo = "slsqp";
  row.n = 1;
  row.m1 = {kNaN, kNaN, kNaN};
  row.m2 = {-kNaN, -kNaN, -kNaN};
  row.m3 = {0, 0, 0};
  row.m4 = {std::numeric_limits<double>::infinity(), kNaN, kNaN};
  const std::string table = summary_table({row});
  EXPECT_EQ(table.find("nan"), std::string::npos) << table;
  EXPECT_EQ(table.find("inf"), std::string::npos) << table;
  std::size_t count = 0;
  for (std::size_t at = table.find("n/a"); at != std::string::npos; at = table.find("n/a", at + 1)) ++count;
  EXPECT_EQ(count, 3u) << table;  // m1, m2 and m4; m3 = 0 is a value
  EXPECT_EQ(format_cell(0.25, 3), "0.25");
  EXPECT_EQ(format_cell(-kNaN, 3), "n/a");
}

// A name longer than its column widens the column: every row still reads
// as separate fields (was "rb1_geometrysafe-trust" in `bench robot`).
TEST(BenchmarkSuite, LongNamesWidenTheirColumns) {
  BenchmarkSummaryRow short_row, long_row;
  short_row.problem = "g07";
  short_row.algo = "slsqp";
  long_row.problem = "icub_e1_geometry";
  long_row.algo = "a-method-with-a-long-registry-name";
  const NameColumns w = name_columns({short_row, long_row}, {6, 21});
  EXPECT_EQ(w.problem, 18);
  EXPECT_EQ(w.algo, 36);
  const NameColumns least = name_columns({short_row}, {6, 21});
  EXPECT_EQ(least.problem, 6);
  EXPECT_EQ(least.algo, 21);

  std::istringstream table(summary_table({short_row, long_row}));
  std::string header, first, second;
  std::getline(table, header);
  std::getline(table, first);
  std::getline(table, second);
  EXPECT_EQ(second.rfind("icub_e1_geometry  a-method-with-a-long-registry-name  ", 0), 0u) << second;
  // Both rows (unset metrics read n/a) end where the header does: the
  // columns after the names line up.
  EXPECT_EQ(first.size(), header.size()) << header << '\n' << first;
  EXPECT_EQ(second.size(), header.size()) << header << '\n' << second;
  EXPECT_EQ(header.find("success") + 7, first.find("0/0") + 3) << header << '\n' << first;
}

}  // namespace
}  // namespace safeprio::optimize
