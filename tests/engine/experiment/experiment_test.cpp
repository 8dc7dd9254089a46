#include "safeprio/engine/experiment/experiment.hpp"

#include "engine/scenario_support.hpp"
#include "safeprio/engine/experiment/checkpoint.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;

ScenarioModel short_rb1(long budget, int repetitions = 1, const std::string& algorithm = "cmaes11-constrained") {
  Scenario s = testing::parse_text(testing::short_rb("rb1", "2"));
  s.optimizer.budget = budget;
  s.optimizer.algorithm = algorithm;
  s.repetitions = repetitions;
  return ScenarioModel(std::move(s));
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "experiment" / name;
  fs::remove_all(dir);
  return dir;
}

ExperimentOptions writing_to(const fs::path& dir, int threads) {
  ExperimentOptions options;
  options.out_dir = dir.string();
  options.threads = threads;
  return options;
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

// Everything a run directory holds that must not depend on threads or on
// interruptions: result.json without wall time and execution, the two CSVs.
struct RunFiles {
  std::string result, log, best_rollout;
  bool operator==(const RunFiles&) const = default;
};

RunFiles run_files(const fs::path& dir) {
  return {without_timing(nlohmann::json::parse(std::ifstream(dir / "result.json"))).dump(),
          testing::read_text((dir / "log.csv").string()), testing::read_text((dir / "best_rollout.csv").string())};
}

long log_rows(const fs::path& dir) {
  const std::string text = testing::read_text((dir / "log.csv").string());
  return static_cast<long>(std::count(text.begin(), text.end(), '\n')) - 1;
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
    // The line is that of optimizer.start in rb1.yaml (errors found after parsing keep it).
    const std::string text = testing::read_text(testing::scenario_path("rb1"));
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(text.find("  start:")), '\n'));
    EXPECT_NE(message.find("bad.yaml:" + std::to_string(line) + ": optimizer.start: infeasible start for cmaes11-constrained"),
              std::string::npos)
        << message;
  }
}

// cmaes with a demand for a feasible start: run_experiment must ask the method, not know its name.
class PickyCmaes final : public optimize::Optimizer {
 public:
  explicit PickyCmaes(const optimize::OptimizerSettings& s) : inner_(optimize::make_optimizer("cmaes", s)) {}
  std::string name() const override { return "test-picky-cmaes"; }
  bool needs_feasible_start() const override { return true; }
  std::vector<Eigen::VectorXd> ask() override { return inner_->ask(); }
  void tell(const std::vector<Eigen::VectorXd>& x, const std::vector<optimize::Evaluation>& e) override {
    inner_->tell(x, e);
  }
  std::vector<std::string> stop() const override { return inner_->stop(); }
  optimize::OptimizerResult result() const override { return inner_->result(); }
  nlohmann::json state() const override { return inner_->state(); }
  void set_state(const nlohmann::json& state) override { inner_->set_state(state); }

 private:
  std::unique_ptr<optimize::Optimizer> inner_;
};

TEST(Experiment, TheOptimizerSaysWhetherItNeedsAFeasibleStart) {
  optimize::register_optimizer("test-picky-cmaes",
                               [](const optimize::OptimizerSettings& s) { return std::make_unique<PickyCmaes>(s); });
  Scenario s = testing::parse_text(testing::short_rb("rb1", "2"), "bad.yaml");
  s.constraints.torque_limits.setConstant(1.0);  // gravity alone violates these at t = 0
  s.optimizer.budget = 24;  // two CMA-ES generations of 12
  s.optimizer.algorithm = "test-picky-cmaes";
  const ScenarioModel picky(s);
  try {
    run_experiment(picky, {});
    FAIL() << "expected a ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("optimizer.start: infeasible start for test-picky-cmaes"), std::string::npos)
        << e.what();
  }
  // Plain cmaes may start anywhere.
  s.optimizer.algorithm = "cmaes";
  const ExperimentResult r = run_experiment(ScenarioModel(s), {});
  EXPECT_FALSE(r.start.feasible());
  EXPECT_EQ(r.evaluations, 24);
}

// `safeprio optimize rb1 --algo cmaes --budget 6` used to evaluate nothing (a
// budget below one generation) and fail in the priority profile ("expected
// 15 parameters, got 0"); now the scenario is refused naming the minimum.
TEST(Experiment, CmaesBudgetBelowOneGenerationIsAScenarioError) {
  try {
    run_experiment(short_rb1(6, 1, "cmaes"), {});
    FAIL() << "expected a ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("a budget of 6 evaluations is below one generation (lambda = 12)"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("at least 12"), std::string::npos) << e.what();
  }
  const ExperimentResult r = run_experiment(short_rb1(12, 1, "cmaes"), {});
  ASSERT_EQ(r.repetitions.size(), 1u);
  EXPECT_EQ(r.repetitions[0].optimizer.evaluations, 12);
  EXPECT_EQ(r.repetitions[0].optimizer.x_best.size(), 15);
}

TEST(Experiment, UnknownAlgorithmIsAScenarioError) {
  Scenario s = testing::parse_text(testing::short_rb("rb1", "2"), "bad.yaml");
  s.optimizer.algorithm = "cmaes12";
  const ScenarioModel model(std::move(s));
  EXPECT_THROW(run_experiment(model, {}), ScenarioError);
}

// Repetitions run concurrently; log.csv is written whole repetitions in order.
TEST(Experiment, ParallelRepetitionsGiveTheSameFilesForOneAndTwoThreads) {
  for (const std::string algorithm : {"cmaes11-constrained", "cmaes", "safe-cmaes", "safe-trust"}) {
    SCOPED_TRACE(algorithm);
    const ScenarioModel model = short_rb1(24, 3, algorithm);
    const fs::path one = fresh_dir("threads1_" + algorithm), two = fresh_dir("threads2_" + algorithm);
    run_experiment(model, writing_to(one, 1));
    const ExperimentResult r = run_experiment(model, writing_to(two, 2));
    EXPECT_EQ(run_files(one), run_files(two));
    ASSERT_EQ(r.repetitions.size(), 3u);
    // Every iteration of every repetition has its row, repetition-major.
    long rows = 0;
    for (const auto& rep : r.repetitions) rows += rep.optimizer.iterations;
    EXPECT_EQ(log_rows(two), rows);
    EXPECT_FALSE(fs::exists(two / "checkpoint.json"));
  }
}

// The unsafe counts of log.csv and result.json against a count by hand: the
// (1+1) method has one row per rollout, so a row whose rollout violated a
// constraint (n_violated > 0) is an unsafe rollout; the cumulative column
// must count those rows, and result.json must hold each repetition's total.
TEST(Experiment, UnsafeCountsMatchACountByHand) {
  const ScenarioModel model = short_rb1(40, 2, "cmaes11-constrained");
  const fs::path dir = fresh_dir("unsafe_counts");
  const ExperimentResult r = run_experiment(model, writing_to(dir, 2));
  std::ifstream in(dir / "log.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) header.push_back(cell);
  }
  auto col = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << name;
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t c_rep = col("rep"), c_evals = col("evaluations"), c_violated = col("n_violated"),
                    c_unsafe = col("unsafe_evaluations"), c_fraction = col("unsafe_fraction"),
                    c_rollouts = col("rollouts"), c_unsafe_rollouts = col("unsafe_rollouts"),
                    c_violation = col("unsafe_violation");
  std::vector<long> by_hand(2, 0), rows(2, 0);
  std::vector<double> summed(2, 0.0);
  long total_unsafe = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    const int rep = std::stoi(cells[c_rep]);
    ++rows[static_cast<std::size_t>(rep)];
    const long evals = std::stol(cells[c_evals]);
    ASSERT_EQ(evals, rows[static_cast<std::size_t>(rep)]);  // one rollout per row
    if (std::stoi(cells[c_violated]) > 0) {
      ++by_hand[static_cast<std::size_t>(rep)];
      summed[static_cast<std::size_t>(rep)] += std::stod(cells[col("violation")]);
    }
    EXPECT_EQ(std::stol(cells[c_unsafe]), by_hand[static_cast<std::size_t>(rep)]) << line;
    EXPECT_EQ(std::stol(cells[c_unsafe_rollouts]), by_hand[static_cast<std::size_t>(rep)]);
    EXPECT_EQ(std::stol(cells[c_rollouts]), evals);
    EXPECT_NEAR(std::stod(cells[c_fraction]), static_cast<double>(by_hand[static_cast<std::size_t>(rep)]) / evals, 1e-15);
    EXPECT_NEAR(std::stod(cells[c_violation]), summed[static_cast<std::size_t>(rep)],
                1e-9 * (1.0 + summed[static_cast<std::size_t>(rep)]));
  }
  const nlohmann::json result = nlohmann::json::parse(std::ifstream(dir / "result.json"));
  for (int rep = 0; rep < 2; ++rep) {
    const auto& j = result["repetitions"][static_cast<std::size_t>(rep)];
    EXPECT_EQ(j["unsafe_evaluations"].get<long>(), by_hand[static_cast<std::size_t>(rep)]);
    EXPECT_EQ(j["rollouts"].get<long>(), rows[static_cast<std::size_t>(rep)]);
    EXPECT_EQ(r.repetitions[static_cast<std::size_t>(rep)].unsafe.unsafe, by_hand[static_cast<std::size_t>(rep)]);
    total_unsafe += by_hand[static_cast<std::size_t>(rep)];
  }
  EXPECT_GT(total_unsafe, 0);  // the (1+1) from RB1's start does violate constraints
  EXPECT_EQ(result["unsafe_evaluations"].get<long>(), total_unsafe);
  EXPECT_NEAR(result["unsafe_fraction"].get<double>(), static_cast<double>(total_unsafe) / 80.0, 1e-15);
}

// A run stopped inside the second repetition (and again inside the third)
// and resumed with another thread count ends with the uninterrupted files.
TEST(Experiment, StoppedAndResumedRunEqualsAnUninterruptedOne) {
  for (const std::string algorithm : {"cmaes11-constrained", "cmaes", "safe-cmaes", "safe-trust"}) {
    SCOPED_TRACE(algorithm);
    const long budget = 24;
    const ScenarioModel model = short_rb1(budget, 3, algorithm);
    const fs::path whole = fresh_dir("whole_" + algorithm), split = fresh_dir("split_" + algorithm);
    run_experiment(model, writing_to(whole, 1));

    ExperimentOptions first = writing_to(split, 1);
    first.stop_after = budget + 1;
    const ExperimentResult stopped = run_experiment(model, first);
    ASSERT_EQ(stopped.status, RunStatus::kStopped);
    EXPECT_GE(stopped.session_evaluations, first.stop_after);
    EXPECT_LT(stopped.session_evaluations, 2 * budget);  // inside repetition 1
    ASSERT_TRUE(fs::exists(split / "checkpoint.json"));
    EXPECT_FALSE(fs::exists(split / "result.json"));
    const Checkpoint c = read_checkpoint((split / "checkpoint.json").string());
    EXPECT_TRUE(c.repetitions[0].started() && c.repetitions[1].started() && !c.repetitions[2].started());
    EXPECT_EQ(c.log_rows, log_rows(split));  // repetition 0 is in log.csv, repetition 1's rows in the checkpoint
    EXPECT_GT(c.log_rows, 0);
    EXPECT_FALSE(c.repetitions[1].log_rows.empty());

    // One thread, so that where it stops is certain (with two, repetition 2
    // may run to its end while repetition 1 does its last iteration).
    ExperimentOptions second = writing_to(split, 1);
    second.resume = true;
    second.stop_after = budget;
    ASSERT_EQ(run_experiment(model, second).status, RunStatus::kStopped);

    ExperimentOptions last = writing_to(split, 2);
    last.resume = true;
    const ExperimentResult resumed = run_experiment(model, last);
    ASSERT_EQ(resumed.status, RunStatus::kComplete);
    EXPECT_EQ(resumed.json["execution"]["resumes"], 2);
    EXPECT_EQ(run_files(whole), run_files(split));
    EXPECT_FALSE(fs::exists(split / "checkpoint.json"));
  }
}

// A crash leaves a checkpoint older than the files: log.csv has rows (and
// maybe a torn one) after the checkpointed prefix, result.json may exist.
// Resuming from it still reproduces the uninterrupted run.
TEST(Experiment, ResumeFromAnOlderCheckpointCutsTheLogBack) {
  const ScenarioModel model = short_rb1(20, 2);
  const fs::path whole = fresh_dir("crash_whole"), crashed = fresh_dir("crash");
  run_experiment(model, writing_to(whole, 1));

  ExperimentOptions options = writing_to(crashed, 1);
  options.checkpoint_every = 7;
  options.stop_after = 20 + 7;
  ASSERT_EQ(run_experiment(model, options).status, RunStatus::kStopped);
  const std::string older = testing::read_text((crashed / "checkpoint.json").string());
  const Checkpoint c = checkpoint_from_json(nlohmann::json::parse(older), "checkpoint.json");
  EXPECT_EQ(c.repetitions[1].tracker.evaluations, 7);

  options.resume = true;
  options.stop_after = 0;
  ASSERT_EQ(run_experiment(model, options).status, RunStatus::kComplete);
  std::ofstream(crashed / "checkpoint.json") << older;
  std::ofstream(crashed / "log.csv", std::ios::app) << "1,99,99,torn row";
  options.threads = 2;
  ASSERT_EQ(run_experiment(model, options).status, RunStatus::kComplete);
  EXPECT_EQ(run_files(whole), run_files(crashed));
}

TEST(Experiment, InterruptFlagCheckpointsAndResumes) {
  const ScenarioModel model = short_rb1(10, 2);
  const fs::path whole = fresh_dir("interrupt_whole"), split = fresh_dir("interrupt_split");
  run_experiment(model, writing_to(whole, 2));
  std::atomic<int> signal{15};
  ExperimentOptions options = writing_to(split, 2);
  options.interrupt = &signal;
  const ExperimentResult interrupted = run_experiment(model, options);
  EXPECT_EQ(interrupted.status, RunStatus::kInterrupted);
  EXPECT_EQ(interrupted.interrupt_signal, 15);
  EXPECT_EQ(interrupted.session_evaluations, 0);  // seen before the first iteration
  signal = 0;
  options.resume = true;
  EXPECT_EQ(run_experiment(model, options).status, RunStatus::kComplete);
  EXPECT_EQ(run_files(whole), run_files(split));
}

// The stop file: present before the first iteration, it stops the run there
// (no evaluation), is removed, and the resumed run ends with the files of an
// uninterrupted one. Without ExperimentOptions::stop_file it is ignored.
TEST(Experiment, StopFileCheckpointsIsRemovedAndResumes) {
  const ScenarioModel model = short_rb1(10, 2);
  const fs::path whole = fresh_dir("stopfile_whole"), split = fresh_dir("stopfile_split");
  ExperimentOptions plain = writing_to(whole, 1);
  fs::create_directories(whole);
  std::ofstream(whole / kStopFileName) << "";
  ASSERT_EQ(run_experiment(model, plain).status, RunStatus::kComplete);  // not asked to poll it
  fs::remove(whole / kStopFileName);

  ExperimentOptions options = writing_to(split, 2);
  options.stop_file = true;
  fs::create_directories(split);
  std::ofstream(split / kStopFileName) << "";
  const ExperimentResult stopped = run_experiment(model, options);
  EXPECT_EQ(stopped.status, RunStatus::kStopRequested);
  EXPECT_EQ(stopped.session_evaluations, 0);
  EXPECT_FALSE(fs::exists(split / kStopFileName));
  EXPECT_TRUE(fs::exists(split / "checkpoint.json"));
  options.resume = true;
  EXPECT_EQ(run_experiment(model, options).status, RunStatus::kComplete);
  EXPECT_EQ(run_files(whole), run_files(split));
}

void expect_checkpoint_error(const ScenarioModel& model, const fs::path& dir, const std::vector<std::string>& needles) {
  ExperimentOptions options = writing_to(dir, 1);
  options.resume = true;
  try {
    run_experiment(model, options);
    ADD_FAILURE() << "expected a CheckpointError";
  } catch (const CheckpointError& e) {
    for (const auto& needle : needles) EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Experiment, ResumeRefusesAnotherExperimentOrADamagedDirectory) {
  const fs::path dir = fresh_dir("refuse");
  const std::string file = (dir / "checkpoint.json").string();
  expect_checkpoint_error(short_rb1(10), dir, {file, "no checkpoint to resume from"});

  ExperimentOptions options = writing_to(dir, 1);
  options.stop_after = 4;
  ASSERT_EQ(run_experiment(short_rb1(10), options).status, RunStatus::kStopped);
  const std::string good = testing::read_text(file);

  expect_checkpoint_error(short_rb1(12), dir, {file, "cannot resume a different experiment", "budget was 10, now 12"});
  expect_checkpoint_error(short_rb1(10, 2), dir, {"repetitions was 1, now 2"});
  // (Budget 12: one generation of cmaes at n = 15; below it cmaes refuses the budget.)
  expect_checkpoint_error(short_rb1(12, 1, "cmaes"), dir, {"algorithm was cmaes11-constrained, now cmaes"});
  {
    Scenario s = testing::parse_text(testing::short_rb("rb1", "2"));
    s.optimizer.budget = 10;
    s.seed = 7;
    expect_checkpoint_error(ScenarioModel(std::move(s)), dir, {"seed was 1, now 7"});
  }
  {
    Scenario s = testing::parse_text(testing::short_rb("rb1", "3"));
    s.optimizer.budget = 10;
    expect_checkpoint_error(ScenarioModel(std::move(s)), dir, {"config.yaml hash (the effective scenario)"});
  }

  std::ofstream(file) << good.substr(0, good.size() / 2);
  expect_checkpoint_error(short_rb1(10), dir, {file, "corrupt checkpoint (not valid JSON"});
  auto json = nlohmann::json::parse(good);
  json["repetitions"][0]["optimizer_state"]["sigma"] = "large";
  std::ofstream(file) << json.dump();
  expect_checkpoint_error(short_rb1(10), dir, {file, "repetitions[0].optimizer_state: not a valid cmaes11-constrained state"});

  std::ofstream(file) << good;
  fs::resize_file(dir / "log.csv", 10);
  expect_checkpoint_error(short_rb1(10), dir, {(dir / "log.csv").string(), "does not start with the header"});
  fs::remove(dir / "log.csv");
  expect_checkpoint_error(short_rb1(10), dir, {(dir / "log.csv").string(), "missing"});
}

}  // namespace
}  // namespace safeprio::engine
