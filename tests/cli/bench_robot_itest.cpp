// `safeprio bench robot` end to end (tiny budgets): bad input exits 2 naming
// the problem; the record fields; bitwise-identical results for one and two
// threads; kill -9 then --resume ends with the same files.
#include "common/command_run.hpp"
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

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
  // Every best is audited with the whole geometry (a best feasible by the
  // check points may still touch: cmaes-vanilla's penalty lets the links
  // into the wall within 16 rollouts); a cell counts its touching bests.
  std::map<std::string, int> touching;
  for (const auto& r : a["runs"]) {
    ASSERT_TRUE(r["geometry"].is_object()) << r.dump();
    EXPECT_EQ(r["geometry"]["closest_obstacle"], "wall");
    const bool touches = r["geometry"]["touches"].get<bool>();
    EXPECT_EQ(touches, r["geometry"]["closest_m"].get<double>() <= 0.0) << r["geometry"].dump();
    touching[r["algo"].get<std::string>()] += touches ? 1 : 0;
  }
  for (const auto& c : a["cells"]) {
    const std::string algo = c["algo"].get<std::string>();
    EXPECT_EQ(c["bests_touching"], touching[algo]) << algo;
    const fs::path audit = one / "cells" / ("rb1__" + algo) / "audit.json";
    ASSERT_TRUE(fs::exists(audit)) << audit;
    const nlohmann::json doc = nlohmann::json::parse(read_bytes(audit));
    EXPECT_EQ(doc["audits"].size(), 2u);
    EXPECT_EQ(doc["touching"], touching[algo]) << algo;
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

TEST(BenchRobot, ABestWhoseGeometryTouchesIsCountedAndSaidPlainly) {
  // E1 started from the stored E1 baseline's priorities, whose right hand
  // ends inside the wall; with a budget of 1 the start is the best.
  const fs::path file = safeprio::engine::testing::write_scenario_file(
                     kOutRoot / "icub_e1_touching_start.yaml", safeprio::engine::testing::icub_e1_touching_start()),
                 out = kOutRoot / "touching";
  fs::remove_all(out);
  const Outcome o = bench_robot("--scenarios " + file.string() +
                                    " --algos cmaes11-constrained --reps 1 --budget 1 --quiet --out " + out.string(),
                                "touching");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_NE(o.err.find("WARNING: 1 of 1 bests of cmaes11-constrained on icub_e1 touch an obstacle"), std::string::npos)
      << o.err;
  const nlohmann::json j = nlohmann::json::parse(read_bytes(out / "results.json"));
  ASSERT_EQ(j["runs"].size(), 1u);
  const nlohmann::json& run = j["runs"][0];
  EXPECT_EQ(run["feasible"], true);  // by the scenario's own constraints
  EXPECT_EQ(run["geometry"]["touches"], true);
  EXPECT_EQ(run["geometry"]["closest_link"], "r_hand");
  EXPECT_LT(run["geometry"]["closest_m"].get<double>(), -0.001);
  EXPECT_GT(run["geometry"]["closest_m"].get<double>(), -0.006);
  EXPECT_EQ(j["cells"][0]["bests_touching"], 1);
  // summary.csv: the bests_touching column.
  const std::string csv = read_bytes(out / "summary.csv");
  const std::string header = csv.substr(0, csv.find('\n')), row = csv.substr(csv.find('\n') + 1);
  auto column = [](const std::string& line, const std::string& name_or_index, const std::string& head) {
    std::vector<std::string> names, cells;
    std::stringstream h(head), l(line);
    for (std::string c; std::getline(h, c, ',');) names.push_back(c);
    for (std::string c; std::getline(l, c, ',');) cells.push_back(c);
    for (std::size_t i = 0; i < names.size() && i < cells.size(); ++i)
      if (names[i] == name_or_index) return cells[i];
    return std::string("(no column)");
  };
  EXPECT_EQ(column(row.substr(0, row.find('\n')), "bests_touching", header), "1");
  // The report says it plainly.
  const std::string report = read_bytes(out / "report.md");
  EXPECT_NE(report.find("UNSAFE GEOMETRY"), std::string::npos);
  EXPECT_NE(report.find("| 0 of 1 (0 %) | 1 of 1 |"), std::string::npos) << report;
  // The cell's audit.json is what `safeprio audit` finds for its repetition.
  const fs::path cell = out / "cells" / "icub_e1__cmaes11-constrained";
  const nlohmann::json stored = nlohmann::json::parse(read_bytes(cell / "audit.json"));
  const auto again = safeprio::test::run_split(std::string("\"") + SAFEPRIO_EXE + "\" audit " + cell.string() +
                                                   " --all-repetitions --out " + (out / "again.json").string(),
                                               kOutRoot / "touching_audit");
  EXPECT_EQ(again.exit_code, 1) << again.err;
  const nlohmann::json fresh = nlohmann::json::parse(read_bytes(out / "again.json"));
  ASSERT_EQ(fresh["audits"].size(), 2u);  // the best and repetition 0
  EXPECT_EQ(stored["audits"][0]["obstacles"].dump(), fresh["audits"][1]["obstacles"].dump());
  EXPECT_EQ(stored["touching"], 1);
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
