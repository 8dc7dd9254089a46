#include "safeprio/engine/experiment.hpp"

#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;

ScenarioModel short_rb1(long budget) {
  Scenario s = testing::parse_text(testing::short_rb("rb1", "2"));
  s.optimizer.budget = budget;
  return ScenarioModel(std::move(s));
}

nlohmann::json without_timing(nlohmann::json j) {
  j.erase("wall_s");
  j.erase("execution");
  return j;
}

std::string first_line(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

TEST(Experiment, WritesTheRunDirectory) {
  const ScenarioModel model = short_rb1(12);
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "experiment_run";
  fs::remove_all(dir);
  ExperimentOptions options;
  options.out_dir = dir.string();
  const ExperimentResult r = run_experiment(model, options);
  for (const char* file : {"config.yaml", "log.csv", "result.json", "best_rollout.csv"})
    EXPECT_TRUE(fs::exists(dir / file)) << file;
  EXPECT_EQ(first_line(dir / "log.csv"), log_header(15));
  EXPECT_EQ(first_line(dir / "best_rollout.csv").substr(0, 14), "t,q_joint_1,q_");
  const auto json = nlohmann::json::parse(std::ifstream(dir / "result.json"));
  for (const char* key : {"scenario", "algo", "seed", "start_params", "start_fitness", "best_params", "best_fitness",
                          "constraints", "n_constraints", "violations", "evaluations", "version", "repetitions", "model"})
    EXPECT_TRUE(json.contains(key)) << key;
  EXPECT_EQ(json["n_constraints"], 32);
  EXPECT_EQ(json["constraints"].size(), 32u);
  EXPECT_EQ(json["violations"], 0);  // (1+1) keeps a feasible parent
  EXPECT_GE(json["best_fitness"].get<double>(), json["start_fitness"].get<double>());
  EXPECT_EQ(json["evaluations"], 12);
  // The effective configuration is a loadable scenario equal to the one run.
  EXPECT_EQ(to_yaml(load_scenario((dir / "config.yaml").string())), to_yaml(model.scenario()));
  EXPECT_EQ(r.best.fitness, json["best_fitness"].get<double>());
}

TEST(Experiment, ResultIsBitwiseIdenticalForOneAndTwoThreads) {
  const ScenarioModel model = short_rb1(10);
  ExperimentOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const auto a = run_experiment(model, one);
  const auto b = run_experiment(model, two);
  EXPECT_EQ(without_timing(a.json).dump(), without_timing(b.json).dump());
}

TEST(Experiment, InfeasibleStartForCmaes11IsAScenarioError) {
  Scenario s = testing::parse_text(testing::short_rb("rb1", "2"), "bad.yaml");
  s.constraints.torque_limits.setConstant(1.0);  // gravity alone violates these at t = 0
  const ScenarioModel model(std::move(s));
  try {
    run_experiment(model, {});
    FAIL() << "expected a ScenarioError";
  } catch (const ScenarioError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("bad.yaml: optimizer.start: infeasible start for cmaes11-constrained"), std::string::npos)
        << message;
  }
}

TEST(Experiment, UnknownAlgorithmIsAScenarioError) {
  Scenario s = testing::parse_text(testing::short_rb("rb1", "2"), "bad.yaml");
  s.optimizer.algorithm = "cmaes12";
  const ScenarioModel model(std::move(s));
  EXPECT_THROW(run_experiment(model, {}), ScenarioError);
}

}  // namespace
}  // namespace safeprio::engine
