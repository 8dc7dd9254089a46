// The safeprio executable on scenarios: exit codes and messages for bad
// input, and thread-count independence of result.json.
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using testing::edited;

struct CommandRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

CommandRun run_cli(const std::string& args) {
  CommandRun r;
  const std::string command = std::string(SAFEPRIO_EXE) + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  while (std::size_t n = fread(buffer, 1, sizeof buffer, pipe)) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

fs::path out_dir(const std::string& name) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "cli" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A scenario file next to the bundled ones (its relative URDF path resolves).
fs::path write_scenario(const std::string& file, const std::string& text) {
  const fs::path path = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "cli" / file;
  fs::create_directories(path.parent_path());
  fs::remove_all(path);
  std::string fixed = text;
  const std::string from = "urdf: ../robots/", to = "urdf: " + testing::scenario_dir() + "/../robots/";
  fixed.replace(fixed.find(from), from.size(), to);
  std::ofstream(path) << fixed;
  return path;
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

}  // namespace
}  // namespace safeprio::engine
