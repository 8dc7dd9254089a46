// `safeprio bench robot` end to end (tiny budgets): bad input exits 2 naming
// the problem; the record fields; bitwise-identical results for one and two
// threads; kill -9 then --resume ends with the same files.
#include "common/command_run.hpp"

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

const fs::path kOutRoot = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "bench_robot_itest";
const std::string kSmall = "--scenarios rb1 --algos cmaes-vanilla,cmaes11-constrained --reps 2 --budget 16 --quiet";

using safeprio::test::read_bytes;
using Outcome = safeprio::test::SplitRun;

/// `safeprio bench robot ARGS`, its output kept under kOutRoot/TAG.
Outcome bench_robot(const std::string& args, const std::string& tag) {
  return safeprio::test::run_split(std::string("\"") + SAFEPRIO_EXE + "\" bench robot " + args, kOutRoot / tag);
}

/// results.json without the execution fields (wall times, simulated steps).
nlohmann::json deterministic(const fs::path& dir) {
  nlohmann::json j = nlohmann::json::parse(read_bytes(dir / "results.json"));
  j.erase("wall_s");
  for (auto& r : j["runs"]) r.erase("wall_s");
  for (auto& c : j["cells"]) {
    c.erase("wall_s");
    c.erase("simulated_steps");
  }
  return j;
}

TEST(BenchRobot, BadInputExitsTwoNamingTheProblem) {
  const std::string out = " --out " + (kOutRoot / "bad").string();
  const struct {
    std::string args, expected;
  } cases[] = {
      {"--scenarios rb9", "unknown scenario 'rb9'"},
      {"--algos cmaes11-constrained,nope", "unknown optimizer 'nope'"},
      {"--budget 0", "--budget must be >= 1"},
      {"--budget -5", "--budget must be >= 1"},
      {"--reps 0", "--reps must be >= 1"},
      {"--scenarios rb1,rb1", "two scenarios are named 'rb1'"},
  };
  for (const auto& c : cases) {
    const Outcome o = bench_robot(c.args + out, "bad");
    EXPECT_EQ(o.exit_code, 2) << c.args;
    EXPECT_NE(o.err.find(c.expected), std::string::npos) << c.args << ": " << o.err;
  }
}

TEST(BenchRobot, InfeasibleStartIsRefusedForTheFeasibleStartMethod) {
  // rb1 with every priority at the box's upper end: the start violates a constraint.
  std::string text = read_bytes(fs::path(SAFEPRIO_SOURCE_DIR) / "assets/scenarios/rb1.yaml");
  const auto at = text.find("  start: [");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, text.find('\n', at) - at, "  start: [14, 14, 14, 14, 14, 14, 14, 14, 14, 14, 14, 14, 14, 14, 14]");
  const auto urdf = text.find("../robots/");
  ASSERT_NE(urdf, std::string::npos);
  text.replace(urdf, 10, (fs::path(SAFEPRIO_SOURCE_DIR) / "assets/robots/").string());
  fs::create_directories(kOutRoot);
  const fs::path file = kOutRoot / "rb1_infeasible_start.yaml";
  std::ofstream(file) << text;
  const Outcome o = bench_robot("--scenarios " + file.string() +
                                    " --algos cmaes11-constrained --reps 1 --budget 1 --out " +
                                    (kOutRoot / "bad").string(),
                                "infeasible");
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.err.find("needs a feasible start"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find(file.string()), std::string::npos) << o.err;
}

TEST(BenchRobot, RecordsAndThreadIndependence) {
  const fs::path one = kOutRoot / "threads1", two = kOutRoot / "threads2";
  fs::remove_all(one);
  fs::remove_all(two);
  ASSERT_EQ(bench_robot(kSmall + " --threads 1 --out " + one.string(), "t1").exit_code, 0);
  ASSERT_EQ(bench_robot(kSmall + " --threads 2 --no-report --out " + two.string(), "t2").exit_code, 0);
  const nlohmann::json a = deterministic(one);
  EXPECT_EQ(a, deterministic(two));
  EXPECT_EQ(safeprio::test::without_last_column(read_bytes(one / "summary.csv")), safeprio::test::without_last_column(read_bytes(two / "summary.csv")));
  EXPECT_EQ(a["kind"], "robot");
  EXPECT_EQ(a["feasibility_tolerance"], 0.0);
  ASSERT_EQ(a["runs"].size(), 4u);
  for (const auto& r : a["runs"]) {
    for (const char* key : {"problem", "algo", "rep", "m2", "m3", "m4", "evaluations", "objective_evaluations",
                            "x_best", "trace", "fitness"})
      EXPECT_TRUE(r.contains(key)) << key;
    EXPECT_FALSE(r.contains("m1"));
    EXPECT_EQ(r["problem"], "rb1");
    EXPECT_LE(r["evaluations"].get<long>(), 16);
    EXPECT_GE(r["m2"].get<double>(), 0.0);
    // m4 is f = −φ of the best.
    EXPECT_EQ(r["m4"].get<double>(), -r["fitness"].get<double>());
  }
  // The (1+1) with covariance constrained adaptation keeps a feasible best.
  for (const auto& r : a["runs"])
    if (r["algo"] == "cmaes11-constrained") {
      EXPECT_EQ(r["m2"].get<double>(), 0.0);
    }
  EXPECT_TRUE(fs::exists(one / "bench_rb1_metrics.png"));
  EXPECT_TRUE(fs::exists(one / "bench_rb1_convergence.png"));
  EXPECT_NE(read_bytes(one / "report.md").find("| rb1 | cmaes11-constrained | 2 |"), std::string::npos);
}

TEST(BenchRobot, KillThenResumeEndsWithTheSameFiles) {
  const fs::path whole = kOutRoot / "whole", killed = kOutRoot / "killed";
  fs::remove_all(whole);
  fs::remove_all(killed);
  const std::string args = kSmall + " --threads 1 --no-report --checkpoint-every 4";
  ASSERT_EQ(bench_robot(args + " --out " + whole.string(), "whole").exit_code, 0);
  // Killed once the first cell is done and the second has a checkpoint.
  const fs::path second = killed / "cells" / "rb1__cmaes11-constrained" / "checkpoint.json";
  const std::string command = "sh -c '\"" + std::string(SAFEPRIO_EXE) + "\" bench robot " + args + " --out \"" +
                              killed.string() + "\" > /dev/null 2>&1 & pid=$!; while [ ! -e \"" + second.string() +
                              "\" ] && kill -0 $pid 2>/dev/null; do sleep 0.02; done; kill -9 $pid; wait $pid'";
  ASSERT_NE(std::system(command.c_str()), -1);
  ASSERT_TRUE(fs::exists(killed / "cells")) << "nothing was written before the kill";
  EXPECT_FALSE(fs::exists(killed / "results.json"));
  ASSERT_EQ(bench_robot(args + " --resume --out " + killed.string(), "resume").exit_code, 0);
  EXPECT_EQ(deterministic(whole), deterministic(killed));
  EXPECT_EQ(safeprio::test::without_last_column(read_bytes(whole / "summary.csv")), safeprio::test::without_last_column(read_bytes(killed / "summary.csv")));
  for (const char* cell : {"rb1__cmaes-vanilla", "rb1__cmaes11-constrained"})
    EXPECT_EQ(read_bytes(whole / "cells" / cell / "log.csv"), read_bytes(killed / "cells" / cell / "log.csv")) << cell;
}

TEST(BenchRobot, ResumeWithoutABenchmarkIsBadInput) {
  const fs::path none = kOutRoot / "none";
  fs::remove_all(none);
  const Outcome o = bench_robot(kSmall + " --resume --out " + none.string(), "none");
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.err.find("no benchmark to resume"), std::string::npos) << o.err;
}

}  // namespace
