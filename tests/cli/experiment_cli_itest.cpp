// The safeprio executable on scenarios: exit codes and messages for bad
// input, and thread-count independence of result.json.
#include "common/command_run.hpp"
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sys/wait.h>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using testing::edited;

using safeprio::test::CommandRun;
CommandRun run_cli(const std::string& args) { return safeprio::test::run_safeprio(args); }

fs::path out_dir(const std::string& name) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "cli" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A scenario file next to the bundled ones (its relative URDF path resolves).
fs::path write_scenario(const std::string& file, const std::string& text) {
  const fs::path path = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "cli" / file;
  fs::remove_all(path);
  return testing::write_scenario_file(path, text);
}

void expect_bad_input(const std::string& file, const std::string& text, const std::vector<std::string>& needles) {
  const fs::path path = write_scenario(file, text);
  const CommandRun r = run_cli("optimize " + path.string() + " --quiet --no-report --out " + out_dir("run_" + file).string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  for (const auto& needle : needles) EXPECT_NE(r.output.find(needle), std::string::npos) << needle << " in\n" << r.output;
}

TEST(OptimizeCli, BadScenariosExitWithCodeTwoAndSayWhere) {
  expect_bad_input("missing_key.yaml", edited("rb1", "    frame: ee\n", ""),
                   {"missing_key.yaml:", "tasks[0].frame", "missing required key"});
  expect_bad_input("unknown_key.yaml", edited("rb1", "clearance: 0.01", "clearence: 0.01"),
                   {"unknown_key.yaml:", "constraints.obstacle_distance.clearence", "did you mean 'clearance'"});
  expect_bad_input("wrong_type.yaml", edited("rb1", "budget: 400", "budget: many"),
                   {"wrong_type.yaml:", "optimizer.budget", "expected a number, got 'many'"});
  expect_bad_input("unknown_frame.yaml", edited("rb1", "frame: ee", "frame: hand"),
                   {"unknown_frame.yaml", "tasks[0].frame", "unknown frame 'hand'"});
  expect_bad_input("unknown_joint.yaml", edited("rb1", "robot:\n", "robot:\n  locked_joints: {joint_8: 0}\n"),
                   {"unknown_joint.yaml", "robot", "joint_8"});
  expect_bad_input("outside_box.yaml", edited("rb1", "start: [0, 0, 0, 0, 0, 14,", "start: [0, 0, 0, 0, 0, 20,"),
                   {"outside_box.yaml", "optimizer.start", "outside the search box"});
  expect_bad_input("infeasible_start.yaml",
                   edited("rb1", "start: [0, 0, 0, 0, 0, 14, 14, 14, 14, 14, 0, 0, 0, 0, 0]", "start: 14"),
                   {"infeasible_start.yaml", "optimizer.start", "infeasible start for cmaes11-constrained"});
}

TEST(OptimizeCli, ResultJsonIsBitwiseIdenticalForOneAndTwoThreads) {
  const fs::path path = write_scenario("short_rb2.yaml", testing::short_rb("rb2", "2"));
  std::vector<nlohmann::json> results;
  for (int threads : {1, 2}) {
    const fs::path dir = out_dir("threads_" + std::to_string(threads));
    const CommandRun r = run_cli("optimize " + path.string() + " --budget 16 --seed 3 --quiet --no-report --threads " +
                      std::to_string(threads) + " --out " + dir.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    auto json = nlohmann::json::parse(std::ifstream(dir / "result.json"));
    json.erase("wall_s");
    json.erase("execution");
    results.push_back(json);
  }
  EXPECT_EQ(results[0].dump(), results[1].dump());

  // Replay reproduces the stored values bitwise; a tampered file fails with 1.
  const fs::path stored = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "cli" / "threads_2" / "result.json";
  EXPECT_EQ(run_cli("replay " + path.string() + " --result " + stored.string()).exit_code, 0);
  auto tampered = nlohmann::json::parse(std::ifstream(stored));
  tampered["best_fitness"] = tampered["best_fitness"].get<double>() * (1 + 1e-15);
  const fs::path bad = stored.parent_path() / "tampered.json";
  std::ofstream(bad) << tampered.dump();
  EXPECT_EQ(run_cli("replay " + path.string() + " --result " + bad.string()).exit_code, 1);

  const fs::path csv = stored.parent_path() / "sim.csv";
  const CommandRun sim = run_cli("simulate " + path.string() + " --result " + stored.string() + " --out " + csv.string());
  EXPECT_EQ(sim.exit_code, 0) << sim.output;
  EXPECT_TRUE(fs::exists(csv));
  EXPECT_EQ(run_cli("simulate " + path.string() + " --params 1,2,3").exit_code, 2);
}

std::string comparable_files(const fs::path& dir) {
  auto json = nlohmann::json::parse(std::ifstream(dir / "result.json"));
  json.erase("wall_s");
  json.erase("execution");
  return json.dump() + testing::read_text((dir / "log.csv").string()) +
         testing::read_text((dir / "best_rollout.csv").string());
}

TEST(OptimizeCli, StopAfterExitsWithSeventyFiveAndResumeFinishesTheSameRun) {
  const fs::path path = write_scenario("resume_rb1.yaml", testing::short_rb("rb1", "2"));
  const std::string run = "optimize " + path.string() + " --algo cmaes --budget 24 --reps 2 --quiet --no-report ";
  const fs::path whole = out_dir("resume_whole"), split = out_dir("resume_split");
  ASSERT_EQ(run_cli(run + "--out " + whole.string()).exit_code, 0);

  const CommandRun stopped = run_cli(run + "--threads 1 --stop-after 30 --out " + split.string());
  EXPECT_EQ(stopped.exit_code, 75) << stopped.output;
  EXPECT_NE(stopped.output.find("stopped after 36 evaluations (--stop-after); checkpoint written to " +
                                (split / "checkpoint.json").string()),
            std::string::npos)
      << stopped.output;
  EXPECT_NE(stopped.output.find("resume with the same command and --resume " + split.string()), std::string::npos);

  const CommandRun other = run_cli(run + "--seed 5 --resume " + split.string());
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find((split / "checkpoint.json").string() + ": cannot resume a different experiment"),
            std::string::npos)
      << other.output;
  EXPECT_NE(other.output.find("seed was 1, now 5"), std::string::npos) << other.output;

  const CommandRun resumed = run_cli(run + "--threads 2 --resume " + split.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(comparable_files(whole), comparable_files(split));

  // A complete run has nothing to resume: success, nothing rewritten.
  const auto before = fs::last_write_time(split / "result.json");
  const CommandRun again = run_cli(run + "--out " + split.string() + " --resume");
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("the run is already complete"), std::string::npos) << again.output;
  EXPECT_EQ(fs::last_write_time(split / "result.json"), before);
  EXPECT_EQ(comparable_files(whole), comparable_files(split));

  // Nothing to resume in a directory that does not exist.
  const CommandRun missing = run_cli(run + "--resume " + (split / "no_such_run").string());
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("no checkpoint to resume from"), std::string::npos) << missing.output;
}

// `simulate --result FILE --repetition K` re-simulates repetition K's best:
// its fitness is the one the run stored for that repetition (to the 10
// digits simulate prints), and a repetition the run does not have is bad
// input naming it.
double printed_fitness(const std::string& output) {
  const auto at = output.find("fitness ");
  if (at == std::string::npos) return std::numeric_limits<double>::quiet_NaN();
  return std::stod(output.substr(at + 8));
}

TEST(OptimizeCli, SimulateARepetitionsBestReproducesItsStoredFitness) {
  const fs::path path = write_scenario("reps_rb1.yaml", testing::short_rb("rb1", "2"));
  const fs::path dir = out_dir("simulate_repetition");
  ASSERT_EQ(run_cli("optimize " + path.string() + " --algo cmaes --budget 24 --reps 2 --seed 4 --quiet --no-report --out " +
                    dir.string())
                .exit_code,
            0);
  const auto result = nlohmann::json::parse(std::ifstream(dir / "result.json"));
  const std::string file = (dir / "result.json").string();
  std::vector<double> fitness;
  for (int k : {0, 1}) {
    const double stored = result["repetitions"][static_cast<std::size_t>(k)]["best_fitness"].get<double>();
    const CommandRun sim = run_cli("simulate " + path.string() + " --result " + file + " --repetition " + std::to_string(k));
    ASSERT_EQ(sim.exit_code, 0) << sim.output;
    fitness.push_back(printed_fitness(sim.output));
    EXPECT_NEAR(fitness.back(), stored, 1e-9 * std::abs(stored)) << sim.output;
  }
  ASSERT_NE(result["repetitions"][0]["best_params"], result["repetitions"][1]["best_params"]);
  EXPECT_NE(fitness[0], fitness[1]);

  const CommandRun missing = run_cli("simulate " + path.string() + " --result " + file + " --repetition 2");
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find(file + ": repetitions[2]: no such repetition (the run has 2, numbered from 0)"),
            std::string::npos)
      << missing.output;
  EXPECT_EQ(run_cli("simulate " + path.string() + " --repetition 0").exit_code, 2);
}

// Ctrl-C: the run checkpoints at the next iteration boundary and exits with
// 130; where it stopped depends on timing, the resumed result does not.
TEST(OptimizeCli, SigintCheckpointsAndExitsWith130) {
  const fs::path path = write_scenario("sigint_rb1.yaml", testing::short_rb("rb1", "2"));
  const std::string run = "optimize " + path.string() + " --budget 100 --reps 2 --quiet --no-report ";
  const fs::path whole = out_dir("sigint_whole"), split = out_dir("sigint_split");
  ASSERT_EQ(run_cli(run + "--out " + whole.string()).exit_code, 0);

  // Interrupt once the first periodic checkpoint exists, i.e. mid-run.
  const std::string script = "sh -c '" + std::string(SAFEPRIO_EXE) + " " + run + "--threads 2 --checkpoint-every 10 --out " +
                             split.string() + " 2>&1 & pid=$!; while [ ! -f " + (split / "checkpoint.json").string() +
                             " ]; do sleep 0.02; done; kill -INT $pid; wait $pid; echo exit=$?'";
  FILE* pipe = popen(script.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buffer[4096];
  while (std::size_t n = fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, n);
  pclose(pipe);
  EXPECT_NE(output.find("exit=130"), std::string::npos) << output;
  EXPECT_NE(output.find("interrupted by signal 2; checkpoint written to"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(split / "result.json"));

  const CommandRun resumed = run_cli(run + "--threads 1 --resume " + split.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(comparable_files(whole), comparable_files(split));
}

}  // namespace
}  // namespace safeprio::engine
