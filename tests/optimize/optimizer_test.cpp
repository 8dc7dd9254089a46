// The registry and the serial run() driver.
#include "safeprio/optimize/optimizer.hpp"

#include "optimize/optimizer_test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

namespace safeprio::optimize {
namespace {

/// g ≤ 0 iff x ≥ 1 componentwise; f = Σx. Counts the objective calls it really made.
class CountingProblem final : public Problem {
 public:
  std::string name() const override { return "counting"; }
  int dimension() const override { return 2; }
  int constraint_count() const override { return 2; }
  Bounds bounds() const override { return {Eigen::Vector2d(-5, -5), Eigen::Vector2d(5, 5)}; }
  Evaluation evaluate(const Eigen::VectorXd& x, EvaluationMode mode) const override {
    Evaluation e;
    e.g = {1.0 - x[0], 1.0 - x[1]};
    ++constraint_calls;
    if (mode == EvaluationMode::kConstraintsFirst && !e.feasible()) {
      e.objective_evaluated = false;
      return e;
    }
    ++objective_calls;
    e.f = x.sum();
    return e;
  }
  mutable long objective_calls = 0;
  mutable long constraint_calls = 0;
};

OptimizerSettings counting_settings(long budget) {
  OptimizerSettings s;
  const CountingProblem p;
  s.bounds = p.bounds();
  s.x0 = Eigen::Vector2d(3, 3);
  s.initial_step = Eigen::Vector2d(1, 1);
  s.constraint_count = 2;
  s.max_evaluations = budget;
  return s;
}

TEST(OptimizerRegistry, BuiltinMethodsAreRegisteredWithoutStaticInitializers) {
  const auto names = optimizer_names();
  for (const char* expected : {"cmaes", "cmaes-vanilla", "cmaes-adaptive", "cmaes11-constrained", "cmaes11-restarts",
                              "cmaes11-calibrated"})
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  for (const auto& name : names) EXPECT_EQ(make_optimizer(name, counting_settings(100))->name(), name);
}

TEST(OptimizerRegistry, UnknownNameListsTheKnownOnes) {
  try {
    make_optimizer("no-such-method", counting_settings(100));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::strstr(e.what(), "no-such-method"), nullptr);
    EXPECT_NE(std::strstr(e.what(), "cmaes11-constrained"), nullptr) << e.what();
  }
}

TEST(OptimizerRegistry, RegisterOptimizerAddsAMethod) {
  register_optimizer("test-alias", [](const OptimizerSettings& s) { return make_optimizer("cmaes11-constrained", s); });
  EXPECT_EQ(make_optimizer("test-alias", counting_settings(100))->name(), "cmaes11-constrained");
  EXPECT_THROW(register_optimizer("", [](const OptimizerSettings& s) { return make_optimizer("cmaes", s); }),
               std::invalid_argument);
}

// A driver checks the start up front when the method says it needs a
// feasible one; what the method says must match what its tell() does.
TEST(OptimizerRegistry, NeedsFeasibleStartIsTrueExactlyForMethodsThatRejectAnInfeasibleStart) {
  int needing = 0;
  for (const auto& name : optimizer_names()) {
    OptimizerSettings s = counting_settings(60);
    s.x0 = Eigen::Vector2d(0, 0);  // violates both constraints
    auto opt = make_optimizer(name, s);
    const CountingProblem problem;
    bool rejected = false;
    try {
      run(*opt, problem);
    } catch (const std::invalid_argument&) {
      rejected = true;
    }
    EXPECT_EQ(opt->needs_feasible_start(), rejected) << name;
    needing += opt->needs_feasible_start() ? 1 : 0;
  }
  EXPECT_GE(needing, 1);  // cmaes11-constrained at least
  EXPECT_TRUE(make_optimizer("cmaes11-constrained", counting_settings(10))->needs_feasible_start());
  EXPECT_FALSE(make_optimizer("cmaes", counting_settings(10))->needs_feasible_start());
}

TEST(OptimizerRun, CountsObjectiveAndConstraintEvaluationsAsTheProblemDid) {
  for (const std::string algo : {"cmaes11-constrained", "cmaes-vanilla", "cmaes-adaptive"}) {
    CountingProblem problem;
    auto opt = make_optimizer(algo, counting_settings(600));
    long callbacks = 0;
    const OptimizerResult r = run(*opt, problem, [&](const Optimizer&) { ++callbacks; });
    EXPECT_EQ(r.objective_evaluations, problem.objective_calls) << algo;
    EXPECT_EQ(r.constraint_evaluations, problem.constraint_calls) << algo;
    EXPECT_EQ(r.evaluations, problem.constraint_calls) << algo;
    EXPECT_LE(r.evaluations, 600) << algo << ": the budget is a hard limit";
    EXPECT_EQ(callbacks, r.iterations) << algo;
    EXPECT_FALSE(r.stop_reasons.empty()) << algo;
    // The optimum is (1, 1) with f = 2.
    EXPECT_TRUE(r.feasible) << algo;
    EXPECT_NEAR(r.f_best, 2.0, 1e-3) << algo;
    if (opt->evaluation_mode() == EvaluationMode::kConstraintsFirst) {
      EXPECT_LT(problem.objective_calls, problem.constraint_calls) << algo << " skips infeasible objectives";
    } else {
      EXPECT_EQ(problem.objective_calls, problem.constraint_calls) << algo;
    }
  }
}

// The library's own methods, read before any test registers a fake one (tests
// of one executable share the registry when run in one process).
const std::vector<std::string> kLibraryMethods = optimizer_names();

TEST(OptimizerRun, StopsAtTheBudgetForEveryMethod) {
  const testing::SmoothFunction rosenbrock(testing::SmoothFunction::Kind::kRosenbrock, 6);
  ASSERT_FALSE(kLibraryMethods.empty());
  for (const auto& name : kLibraryMethods) {
    OptimizerSettings s;
    s.bounds = rosenbrock.bounds();
    s.x0 = Eigen::VectorXd::Constant(6, -2.0);
    s.initial_step = Eigen::VectorXd::Constant(6, 0.5);
    s.max_evaluations = 97;
    auto opt = make_optimizer(name, s);
    const OptimizerResult r = run(*opt, rosenbrock);
    EXPECT_LE(r.evaluations, 97) << name;
    EXPECT_GT(r.evaluations, 80) << name;
    EXPECT_NE(std::find(r.stop_reasons.begin(), r.stop_reasons.end(), "max_evaluations"), r.stop_reasons.end())
        << name;
  }
}

}  // namespace
}  // namespace safeprio::optimize

namespace safeprio::optimize {
namespace {

// Scenario files hand options over as doubles: an integer option takes 12.0
// as 12 and still refuses a fraction.
TEST(OptimizerOptions, IntegerOptionsAcceptWholeDoublesOnly) {
  OptimizerSettings s;
  s.bounds = {Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1)};
  s.x0 = Eigen::Vector2d(0.5, 0.5);
  s.initial_step = Eigen::Vector2d(0.1, 0.1);
  s.max_evaluations = 10;
  s.options = {{"stall_iterations", 12.0}};
  EXPECT_NO_THROW(make_optimizer("cmaes11-constrained", s));
  s.options = {{"stall_iterations", 12.5}};
  EXPECT_THROW(make_optimizer("cmaes11-constrained", s), std::invalid_argument);
  s.options = {{"stall_iterations", "twelve"}};
  EXPECT_THROW(make_optimizer("cmaes11-constrained", s), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::optimize
