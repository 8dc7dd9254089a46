// `safeprio start`: the phase-1 search for a feasible optimizer.start. The
// found start is checked independently (a `simulate` of the written file's
// start violates nothing, and `optimize` with the (1+1) method, which refuses
// an infeasible start, accepts it); a scenario that no priority can make
// feasible is refused with exit 1, naming its worst constraints, and nothing
// is written.
#include "common/command_run.hpp"
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using safeprio::test::CommandRun;
using safeprio::test::run_safeprio;

const std::string kRb1Start = "start: [0, 0, 0, 0, 0, 14, 14, 14, 14, 14, 0, 0, 0, 0, 0]";

// RB1 shortened to `duration_s` with `from` replaced by `to`.
std::string rb1(const std::string& duration_s, const std::string& from, const std::string& to) {
  std::string text = testing::short_rb("rb1", duration_s);
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("test fixture: '" + from + "' not in rb1");
  return text.replace(at, from.size(), to);
}

fs::path dir(const std::string& name) {
  const fs::path d = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "start" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::vector<double> start_of(const fs::path& scenario) {
  return YAML::LoadFile(scenario.string())["optimizer"]["start"].as<std::vector<double>>();
}

std::string joined(const std::vector<double>& v) {
  std::ostringstream text;
  text.precision(17);
  for (std::size_t i = 0; i < v.size(); ++i) text << (i ? "," : "") << v[i];
  return text.str();
}

// The written file's start: a recorded rollout of it violates nothing, and
// the (1+1) method (which refuses an infeasible start) runs from it.
void expect_accepted(const fs::path& written, const fs::path& work) {
  const CommandRun sim =
      run_safeprio("simulate " + written.string() + " --params " + joined(start_of(written)));
  EXPECT_EQ(sim.exit_code, 0) << sim.output;
  EXPECT_NE(sim.output.find(" 0 of "), std::string::npos) << sim.output;
  const CommandRun run = run_safeprio("optimize " + written.string() +
                                      " --algo cmaes11-constrained --budget 3 --threads 1 --quiet --no-report --out " +
                                      (work / "run").string());
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(run.output.find("infeasible start"), std::string::npos) << run.output;
}

// RB1 (5 s) at 14 on every RBF of every task: the end effector comes within
// the wall's clearance (dist_ee__wall = 0.74 at the start). The search finds
// a start the (1+1) method accepts, the same one for 1 and 2 threads.
TEST(StartCommand, FindsAFeasibleStartFromAnInfeasibleOneThatOptimizeAccepts) {
  const fs::path work = dir("from_infeasible");
  const fs::path scenario = testing::write_scenario_file(
      work / "rb1_all_on.yaml", rb1("5", kRb1Start, "start: 14"));
  const fs::path one = work / "found1.yaml", two = work / "found2.yaml";
  const CommandRun r = run_safeprio("start " + scenario.string() + " --budget 200 --threads 1 --out " + one.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("at the start: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("constraints violated, summed violation"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("found a feasible start after"), std::string::npos) << r.output;
  EXPECT_NE(start_of(one), std::vector<double>(15, 14.0));
  expect_accepted(one, work);

  ASSERT_EQ(run_safeprio("start " + scenario.string() + " --budget 200 --threads 2 --out " + two.string()).exit_code, 0);
  EXPECT_EQ(test::read_bytes(one), test::read_bytes(two));
}

// All-off priorities: every α is 0, the controller only compensates gravity
// and Coriolis terms, the arm holds its feasible start pose.
TEST(StartCommand, AllOffPrioritiesOfRb1AreAFeasibleStart) {
  const fs::path work = dir("from_zero");
  const fs::path scenario = testing::write_scenario_file(work / "rb1.yaml", testing::short_rb("rb1", "4"));
  const fs::path out = work / "rb1_zero.yaml";
  const CommandRun r = run_safeprio("start " + scenario.string() + " --from-zero --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("from all-off priorities"), std::string::npos) << r.output;
  EXPECT_EQ(start_of(out), std::vector<double>(15, 0.0));
  expect_accepted(out, work);
}

// A clearance no pose can keep (1 m around a wall the start pose is 0.2 m
// from): exit 1, the worst constraints named, nothing written.
TEST(StartCommand, RefusesWithExitOneNamingTheWorstConstraintsWhenNoneIsFound) {
  const fs::path work = dir("refused");
  const fs::path scenario = testing::write_scenario_file(
      work / "rb1_impossible.yaml", rb1("1", "clearance: 0.01", "clearance: 1.0"));
  const fs::path out = work / "never.yaml";
  const CommandRun r = run_safeprio("start " + scenario.string() + " --budget 13 --out " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no feasible start found within"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the worst: dist_"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("nothing written"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(StartCommand, NeverReplacesAnExistingFileUnlessAsked) {
  const fs::path work = dir("no_clobber");
  const fs::path scenario = testing::write_scenario_file(work / "rb1.yaml", testing::short_rb("rb1", "0.5"));
  const fs::path out = work / "earlier.yaml";
  std::ofstream(out) << "earlier\n";
  const CommandRun r = run_safeprio("start " + scenario.string() + " --from-zero --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("exists; give --force"), std::string::npos) << r.output;
  EXPECT_EQ(test::read_bytes(out), "earlier\n");
  EXPECT_EQ(run_safeprio("start " + scenario.string() + " --from-zero --force --out " + out.string()).exit_code, 0);
  EXPECT_EQ(start_of(out), std::vector<double>(15, 0.0));
}

TEST(StartCommand, RefusesAMethodThatNeedsAFeasibleStartItself) {
  const fs::path work = dir("method");
  const fs::path scenario = testing::write_scenario_file(
      work / "rb1.yaml", rb1("0.5", kRb1Start, "start: 14"));
  const CommandRun r = run_safeprio("start " + scenario.string() + " --algorithm cmaes11-constrained --budget 20 --out " +
                                    (work / "x.yaml").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("needs a feasible start itself"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(work / "x.yaml"));
}

}  // namespace
}  // namespace safeprio::engine
