// Every registered optimizer with budgets at the edges of its first step (1,
// 2, λ − 1, λ and n + 1, λ = CMA-ES's default population for the dimension n),
// through `safeprio optimize` on RB1 and `safeprio bench analytic` on g07:
// each run either returns an evaluated best, or is refused with exit 2 by a
// message naming the method and the budget. No method may end on an internal
// message (SLSQP below 1 + n evaluations once failed with "priority profile:
// expected 15 parameters, got 0", and bench analytic printed nan).
#include "common/command_run.hpp"

#include "safeprio/optimize/optimizer.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <functional>
#include <set>
#include <string>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kOutRoot = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "small_budget_itest";

/// 1, 2, λ − 1, λ, n + 1 for a problem of dimension n (duplicates and 0 removed).
std::set<long> edge_budgets(int n) {
  const long lambda = 4 + static_cast<long>(std::floor(3.0 * std::log(static_cast<double>(n))));  // CMA-ES default
  std::set<long> budgets{1, 2, lambda - 1, lambda, n + 1L};
  budgets.erase(0);
  return budgets;
}

/// A refusal names the method and the budget, and never an internal detail.
void expect_clear_refusal(const std::string& output, const std::string& method, long budget) {
  EXPECT_NE(output.find(method), std::string::npos) << "the refusal names the method:\n" << output;
  EXPECT_NE(output.find("budget of " + std::to_string(budget)), std::string::npos)
      << "the refusal names the budget:\n" << output;
}

void expect_no_internal_message(const std::string& output) {
  for (const char* internal : {"std::", "priority profile", "expected 15 parameters", "nan", "logic_error"})
    EXPECT_EQ(output.find(internal), std::string::npos) << "'" << internal << "' in\n" << output;
}

/// Runs `command(method, budget, out)` for every registered method and edge
/// budget of dimension `n`; a run that is not refused must pass `check`.
void for_every_method_and_budget(int n, const std::string& tag,
                                 const std::function<std::string(const std::string&, long, const fs::path&)>& command,
                                 const std::function<void(const fs::path&, long)>& check) {
  for (const std::string& method : safeprio::optimize::optimizer_names()) {
    for (const long budget : edge_budgets(n)) {
      SCOPED_TRACE(tag + " " + method + " --budget " + std::to_string(budget));
      const fs::path out = kOutRoot / (tag + "_" + method + "_" + std::to_string(budget));
      fs::remove_all(out);
      const safeprio::test::CommandRun r = safeprio::test::run_command(command(method, budget, out));
      expect_no_internal_message(r.output);
      if (r.exit_code == 2) {
        expect_clear_refusal(r.output, method, budget);
        continue;
      }
      ASSERT_EQ(r.exit_code, 0) << r.output;
      check(out, budget);
    }
  }
}

TEST(SmallBudgets, EveryMethodOnRb1EvaluatesItsBestOrRefusesClearly) {
  constexpr int kRb1Parameters = 15;
  for_every_method_and_budget(
      kRb1Parameters, "rb1",
      [](const std::string& method, long budget, const fs::path& out) {
        return std::string("\"") + SAFEPRIO_EXE + "\" optimize rb1 --algo " + method + " --budget " +
               std::to_string(budget) + " --reps 1 --quiet --no-report --out \"" + out.string() + "\"";
      },
      [](const fs::path& out, long budget) {
        const json result = json::parse(safeprio::test::read_bytes(out / "result.json"));
        ASSERT_EQ(result["repetitions"].size(), 1u);
        const json& rep = result["repetitions"][0];
        EXPECT_EQ(rep["best_params"].size(), static_cast<std::size_t>(kRb1Parameters));
        EXPECT_GE(rep["evaluations"].get<long>(), 1);
        EXPECT_LE(rep["evaluations"].get<long>(), budget);
        EXPECT_TRUE(rep["best_fitness"].is_number());
      });
}

TEST(SmallBudgets, EveryMethodOnG07EvaluatesItsBestOrRefusesClearly) {
  constexpr int kG07Parameters = 10;
  for_every_method_and_budget(
      kG07Parameters, "g07",
      [](const std::string& method, long budget, const fs::path& out) {
        return std::string("\"") + SAFEPRIO_EXE + "\" bench analytic --problems g07 --algos " + method +
               " --reps 1 --threads 1 --no-report --budget " + std::to_string(budget) + " --out \"" +
               out.string() + "\"";
      },
      [](const fs::path& out, long budget) {
        const json results = json::parse(safeprio::test::read_bytes(out / "results.json"));
        ASSERT_EQ(results["runs"].size(), 1u);
        const json& run = results["runs"][0];
        EXPECT_EQ(run["x_best"].size(), static_cast<std::size_t>(kG07Parameters));
        EXPECT_GE(run["evaluations"].get<long>(), 1);
        EXPECT_LE(run["evaluations"].get<long>(), budget);
      });
}

// The commands of the report: SLSQP with a budget below its first gradient.
TEST(SmallBudgets, SlsqpBelowItsFirstGradientReturnsItsEvaluatedStart) {
  const fs::path out = kOutRoot / "slsqp_rb1_3";
  fs::remove_all(out);
  const safeprio::test::CommandRun r = safeprio::test::run_command(
      std::string("\"") + SAFEPRIO_EXE + "\" optimize rb1 --algo slsqp --budget 3 --reps 1 --quiet --no-report --out \"" +
      out.string() + "\"");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json result = json::parse(safeprio::test::read_bytes(out / "result.json"));
  // Below 1 + n, the start alone is evaluated, and it is the result.
  EXPECT_EQ(result["repetitions"][0]["evaluations"], 1);
  EXPECT_EQ(result["best_params"], result["start_params"]);
  EXPECT_EQ(result["best_fitness"], result["start_fitness"]);

  const fs::path bench = kOutRoot / "slsqp_bench_robot";
  fs::remove_all(bench);
  const safeprio::test::CommandRun b = safeprio::test::run_command(
      std::string("\"") + SAFEPRIO_EXE + "\" bench robot --scenarios rb1 --algos slsqp --reps 1 --budget 3 --out \"" +
      bench.string() + "\"");
  EXPECT_EQ(b.exit_code, 0) << b.output;
  expect_no_internal_message(b.output);
}

}  // namespace
