// `safeprio bench analytic` end to end: exit codes, messages, files, and
// bitwise-identical results for one and two threads.
#include "common/command_run.hpp"
#include "common/json_support.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

const fs::path kOutRoot = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "cmd_bench_itest";

using safeprio::test::read_bytes;
using Outcome = safeprio::test::SplitRun;

/// `safeprio bench analytic ARGS`, its output kept under kOutRoot/TAG.
Outcome bench(const std::string& args, const std::string& tag) {
  return safeprio::test::run_split(std::string("\"") + SAFEPRIO_EXE + "\" bench analytic " + args, kOutRoot / tag);
}

const std::string kSmall =
    "--problems TR2,g09 --algos cmaes11-constrained,slsqp --reps 4 --budget 800 --exploration 0.1 --seed 5 "
    "--feasibility-tolerance 2e-08";

TEST(CmdBench, ThreadCountDoesNotChangeTheResults) {
  const fs::path one = kOutRoot / "threads1", two = kOutRoot / "threads2";
  fs::remove_all(one);
  fs::remove_all(two);
  const Outcome a = bench(kSmall + " --threads 1 --no-report --out \"" + one.string() + "\"", "threads1");
  const Outcome b = bench(kSmall + " --threads 2 --no-report --out \"" + two.string() + "\"", "threads2");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  nlohmann::json ja = nlohmann::json::parse(read_bytes(one / "results.json"));
  nlohmann::json jb = nlohmann::json::parse(read_bytes(two / "results.json"));
  ASSERT_EQ(ja["runs"].size(), 2u * 2u * 4u);
  EXPECT_TRUE(ja["runs"][0]["wall_s"].is_number());
  safeprio::test::strip_wall_time(ja);
  safeprio::test::strip_wall_time(jb);
  EXPECT_EQ(ja.dump(), jb.dump());
  EXPECT_EQ(safeprio::test::without_last_column(read_bytes(one / "summary.csv")), safeprio::test::without_last_column(read_bytes(two / "summary.csv")));
  // The printed table names every problem × algorithm.
  for (const char* needle : {"TR2", "g09", "cmaes11-constrained", "slsqp", "success"})
    EXPECT_NE(a.out.find(needle), std::string::npos) << needle << " in\n" << a.out;
  // The stored command reproduces the run (threads and out left out).
  EXPECT_EQ(ja["command"], "safeprio bench analytic " + kSmall);
  // The tolerance the runs were judged by is stated with them.
  EXPECT_EQ(ja["feasibility_tolerance"], 2e-8);
  EXPECT_NE(a.out.find("summed violation <= 2e-08"), std::string::npos) << a.out;
}

TEST(CmdBench, BadInputExitsWithTwoAndSaysWhy) {
  const std::string out = " --out \"" + (kOutRoot / "bad").string() + "\"";
  struct Case {
    std::string args, needle;
  };
  const Case cases[] = {
      {"--problems g07,g99", "g99"},
      {"--algos slsqp,annealing", "annealing"},
      {"--algos slsqp --budget 0", "--budget"},
      {"--algos slsqp --budget -10", "--budget"},
      {"--algos slsqp --reps 0", "--reps"},
      {"--algos slsqp --exploration 0", "--exploration"},
      {"--algos slsqp --feasibility-tolerance -1e-9", "--feasibility-tolerance"},
      {"--problems TR2 --algos cmaes11-constrained --start 0,0 --reps 2 --budget 50", "cmaes11-constrained"},
      {"--problems TR2 --start 0,zero", "--start"},
  };
  for (const auto& c : cases) {
    const Outcome o = bench(c.args + out, "bad");
    EXPECT_EQ(o.exit_code, 2) << c.args;
    EXPECT_NE(o.err.find(c.needle), std::string::npos) << c.args << ": " << o.err;
  }
  EXPECT_EQ(bench("--problems TR2", "noout").exit_code, 2);  // --out is required
  EXPECT_EQ(bench("--reps two" + out, "bad").exit_code, 2);  // CLI11's own parse errors map to 2 too
  EXPECT_FALSE(fs::exists(kOutRoot / "bad" / "results.json"));
}

}  // namespace
