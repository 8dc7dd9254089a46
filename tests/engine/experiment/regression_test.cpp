#include "safeprio/engine/experiment/regression.hpp"

#include "engine/regression_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using testing::fresh_dir;
using testing::write_short_rb1;

const Provenance kProvenance{"9.9.9", "abc1234", "2026-01-02T03:04:05Z"};

// A short RB1 run (2 s episodes, 12 evaluations) and the baseline made of it.
struct RunAndBaseline {
  fs::path dir, scenario;
  nlohmann::json result;
  Baseline baseline;
};

RunAndBaseline make_run(const std::string& name, BaselineTolerances tolerances = {}) {
  RunAndBaseline r;
  r.dir = fresh_dir(name);
  r.scenario = write_short_rb1(r.dir);
  const ScenarioModel model(load_scenario(r.scenario.string()));
  ExperimentOptions options;
  options.out_dir = (r.dir / "run").string();
  r.result = run_experiment(model, options).json;
  r.baseline = baseline_from_result(r.result, "result.json", r.scenario.string(), (r.dir / "b.json").string(),
                                    kProvenance, tolerances);
  return r;
}

const CheckResult& check_of(const BaselineOutcome& o, CheckKind kind) {
  for (const auto& c : o.checks)
    if (c.kind == kind) return c;
  throw std::logic_error("no such check");
}

TEST(Regression, BaselineFromARunPassesAgainstThatRun) {
  const RunAndBaseline r = make_run("from_run");
  const Baseline& b = r.baseline;
  EXPECT_EQ(b.scenario, "short_rb1.yaml");  // relative to the baseline's folder
  EXPECT_EQ(b.scenario_path(), r.scenario.lexically_normal().string());
  EXPECT_EQ(b.algorithm, "cmaes11-constrained");
  EXPECT_EQ(b.budget, 12);
  EXPECT_EQ(b.fitness, r.result["best_fitness"].get<double>());
  EXPECT_EQ(b.violations, 0);
  EXPECT_EQ(b.constraints.size(), 32u);

  const BaselineOutcome o = check_baseline(b, {});
  ASSERT_EQ(o.checks.size(), 2u);
  EXPECT_TRUE(o.passed()) << describe(o, o.checks[0]) << "\n" << describe(o, o.checks[1]);
  // Same build, same seed: the replay and the re-run reproduce the run exactly.
  const CheckResult& replay = check_of(o, CheckKind::kReplay);
  EXPECT_EQ(replay.fitness, b.fitness);
  EXPECT_EQ(replay.difference, 0.0);
  const CheckResult& opt = check_of(o, CheckKind::kOptimization);
  EXPECT_EQ(opt.fitness, b.fitness);
  EXPECT_FALSE(opt.improved);
  EXPECT_EQ(opt.evaluations, 12);
  EXPECT_EQ(o.params, b.params);
  EXPECT_EQ(describe(o, replay).rfind("PASS " + b.file + " replay: ", 0), 0u) << describe(o, replay);
}

TEST(Regression, StoredFitnessBeyondToleranceFailsWithinPasses) {
  Baseline b = make_run("tamper").baseline;
  const double phi = b.fitness;
  RegressionOptions replay_only;
  replay_only.replay_only = true;

  b.fitness = phi * (1.0 + 1e-6);  // 1000 × replay_rel_tol
  BaselineOutcome o = check_baseline(b, replay_only);
  ASSERT_EQ(o.checks.size(), 1u);
  EXPECT_FALSE(o.passed());
  const std::string line = describe(o, o.checks[0]);
  EXPECT_EQ(line.rfind("FAIL " + b.file + " replay: ", 0), 0u) << line;
  EXPECT_NE(line.find("replay_rel_tol"), std::string::npos) << line;
  EXPECT_NEAR(o.checks[0].tolerance, 1e-9 * std::abs(b.fitness), 1e-24);

  b.fitness = phi * (1.0 + 1e-10);
  o = check_baseline(b, replay_only);
  EXPECT_TRUE(o.passed()) << describe(o, o.checks[0]);
}

// The allowed drop is measured from the stored φ to the re-optimized best φ,
// which (same seed) is the run's own φ.
TEST(Regression, OptimizationCheckAllowsADropUpToTheTolerance) {
  BaselineTolerances tolerances;
  tolerances.fitness_drop_tol = 0.01;
  Baseline b = make_run("drop", tolerances).baseline;
  const double phi = b.fitness;

  b.fitness = phi + 0.5 * tolerances.fitness_drop_tol;
  BaselineOutcome o = check_baseline(b, {});
  EXPECT_FALSE(check_of(o, CheckKind::kReplay).passed);
  const CheckResult& within = check_of(o, CheckKind::kOptimization);
  EXPECT_TRUE(within.passed) << describe(o, within);
  EXPECT_DOUBLE_EQ(within.difference, -0.5 * tolerances.fitness_drop_tol);

  b.fitness = phi + 2.0 * tolerances.fitness_drop_tol;
  o = check_baseline(b, {});
  const CheckResult& beyond = check_of(o, CheckKind::kOptimization);
  EXPECT_FALSE(beyond.passed);
  EXPECT_EQ(beyond.fitness, phi);
  const std::string line = describe(o, beyond);
  EXPECT_EQ(line.rfind("FAIL " + b.file + " optimization: ", 0), 0u) << line;
  EXPECT_NE(line.find("fitness_drop_tol"), std::string::npos) << line;

  b.fitness = phi - 0.1;  // the new run is better than stored
  o = check_baseline(b, {});
  EXPECT_TRUE(check_of(o, CheckKind::kOptimization).passed);
  EXPECT_TRUE(check_of(o, CheckKind::kOptimization).improved);
}

TEST(Regression, ChangedViolationCountFailsTheReplay) {
  Baseline b = make_run("violations").baseline;
  b.constraints[0] = 0.5;
  b.violations = 1;
  RegressionOptions replay_only;
  replay_only.replay_only = true;
  const BaselineOutcome o = check_baseline(b, replay_only);
  EXPECT_FALSE(o.passed());
  EXPECT_EQ(o.checks[0].stored_violations, 1);
  EXPECT_EQ(o.checks[0].violations, 0);
  EXPECT_NE(describe(o, o.checks[0]).find("violation count changed"), std::string::npos);
}

// A controller change can make the start infeasible for cmaes11-constrained:
// that is a failed check of the baseline, not bad input.
TEST(Regression, OptimizationThatCannotStartFailsTheCheck) {
  const RunAndBaseline r = make_run("cannot_start");
  std::string text = testing::read_text(r.scenario.string());
  const std::string from = "limits: [320, 320, 176, 176, 110, 40, 40]";
  text.replace(text.find(from), from.size(), "limits: [1, 1, 1, 1, 1, 1, 1]");  // gravity alone violates these
  std::ofstream(r.scenario) << text;
  BaselineOutcome o;
  ASSERT_NO_THROW(o = check_baseline(r.baseline, {}));
  ASSERT_EQ(o.checks.size(), 2u);
  EXPECT_FALSE(check_of(o, CheckKind::kReplay).passed);
  const CheckResult& opt = check_of(o, CheckKind::kOptimization);
  EXPECT_FALSE(opt.passed);
  EXPECT_NE(opt.reason.find("could not run"), std::string::npos) << opt.reason;
  EXPECT_NE(opt.reason.find("infeasible start"), std::string::npos) << opt.reason;
  try {
    updated_baseline(r.baseline, o, kProvenance);
    ADD_FAILURE() << "an optimization that did not run must not be stored";
  } catch (const BaselineError& e) {
    EXPECT_NE(std::string(e.what()).find("not updated: the optimization could not run"), std::string::npos) << e.what();
  }
}

TEST(Regression, BaselineFileRoundTrip) {
  const Baseline b = make_run("round_trip").baseline;
  write_baseline(b);
  const Baseline back = read_baseline(b.file);
  EXPECT_EQ(to_json(back), to_json(b));
  EXPECT_EQ(back.params, b.params);  // bitwise: JSON numbers round-trip doubles
  EXPECT_EQ(back.fitness, b.fitness);
  EXPECT_EQ(back.provenance.commit, "abc1234");
}

TEST(Regression, StartBaselineIsReplayOnly) {
  const fs::path dir = fresh_dir("start");
  const fs::path scenario = write_short_rb1(dir);
  const Baseline b = baseline_from_start(scenario.string(), (dir / "start.json").string(), kProvenance, {});
  EXPECT_EQ(b.kind, BaselineKind::kReplay);
  const Scenario s = load_scenario(scenario.string());
  EXPECT_EQ(b.params, std::vector<double>(s.optimizer.start.data(), s.optimizer.start.data() + s.optimizer.start.size()));
  EXPECT_EQ(b.violations, 0);  // the authors' start is feasible
  write_baseline(b);
  const Baseline back = read_baseline(b.file);
  EXPECT_FALSE(to_json(back).contains("run"));
  const BaselineOutcome o = check_baseline(back, {});
  ASSERT_EQ(o.checks.size(), 1u);  // nothing to re-optimize
  EXPECT_TRUE(o.passed()) << describe(o, o.checks[0]);
}

TEST(Regression, UpdateStoresTheNewResultAndKeepsTolerances) {
  BaselineTolerances tolerances;
  tolerances.replay_rel_tol = 1e-12;
  tolerances.fitness_drop_tol = 0.02;
  Baseline b = make_run("update", tolerances).baseline;
  const double phi = b.fitness;
  b.fitness = phi + 1.0;  // as if the controller had changed
  const BaselineOutcome o = check_baseline(b, {});
  EXPECT_FALSE(o.passed());
  const Provenance now{"9.9.10", "def5678", "2026-02-03T04:05:06Z"};
  Baseline updated = updated_baseline(b, o, now);
  EXPECT_EQ(updated.fitness, phi);
  EXPECT_EQ(updated.provenance.commit, "def5678");
  EXPECT_EQ(updated.tolerances.fitness_drop_tol, 0.02);
  EXPECT_EQ(updated.tolerances.replay_rel_tol, 1e-12);
  EXPECT_EQ(updated.budget, b.budget);
  write_baseline(updated);
  EXPECT_TRUE(check_baseline(read_baseline(updated.file), {}).passed());

  BaselineOutcome unsafe = o;
  unsafe.violations = 2;
  EXPECT_THROW(updated_baseline(b, unsafe, now), BaselineError);
}

// --update --replay-only keeps the stored priorities and stores their new φ.
TEST(Regression, UpdateFromAReplayKeepsTheParameters) {
  Baseline b = make_run("update_replay").baseline;
  const double phi = b.fitness;
  b.fitness = phi - 0.5;
  RegressionOptions replay_only;
  replay_only.replay_only = true;
  const BaselineOutcome o = check_baseline(b, replay_only);
  const Baseline updated = updated_baseline(b, o, kProvenance);
  EXPECT_EQ(updated.params, b.params);
  EXPECT_EQ(updated.fitness, phi);
  EXPECT_EQ(updated.evaluations, b.evaluations);
}

TEST(Regression, AnUnsafeRunMakesNoBaseline) {
  const RunAndBaseline r = make_run("unsafe");
  nlohmann::json result = r.result;
  result["constraints"][3] = 0.25;
  try {
    baseline_from_result(result, "result.json", r.scenario.string(), (r.dir / "b.json").string(), kProvenance, {});
    ADD_FAILURE() << "expected a BaselineError";
  } catch (const BaselineError& e) {
    EXPECT_NE(std::string(e.what()).find("result.json: constraints: the run's best violates 1 constraints"),
              std::string::npos)
        << e.what();
  }
}

TEST(Regression, RegressionJsonCountsChecks) {
  Baseline b = make_run("json").baseline;
  RegressionOptions replay_only;
  replay_only.replay_only = true;
  const BaselineOutcome good = check_baseline(b, replay_only);
  b.fitness *= 1.5;
  const BaselineOutcome bad = check_baseline(b, replay_only);
  const nlohmann::json j = regression_json({good, bad}, kProvenance);
  EXPECT_EQ(j["summary"]["checks"], 2);
  EXPECT_EQ(j["summary"]["failed"], 1);
  EXPECT_EQ(j["passed"], false);
  EXPECT_EQ(j["baselines"][1]["checks"][0]["check"], "replay");
  EXPECT_EQ(j["baselines"][1]["checks"][0]["passed"], false);
  EXPECT_EQ(j["provenance"]["commit"], "abc1234");
}

// --- bad baselines: the file, the key and what was expected ----------------

void expect_error(const nlohmann::json& j, const std::string& file, const std::vector<std::string>& needles) {
  try {
    const Baseline b = baseline_from_json(j, file);
    load_baseline_scenario(b);
    ADD_FAILURE() << "expected a BaselineError for " << file;
  } catch (const BaselineError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(file + ": ", 0), 0u) << message;
    for (const auto& needle : needles) EXPECT_NE(message.find(needle), std::string::npos) << needle << " in " << message;
  }
}

TEST(Regression, BadBaselinesNameTheFileAndKey) {
  const RunAndBaseline r = make_run("bad");
  const nlohmann::json good = to_json(r.baseline);
  const std::string file = r.baseline.file;
  auto with = [&](const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = good;
    edit(j);
    return j;
  };
  expect_error(with([](auto& j) { j["solution"].erase("fitness"); }), file, {"solution.fitness", "missing required key"});
  expect_error(with([](auto& j) { j["tolerances"]["replay_rel_tl"] = 1e-9; }), file,
               {"tolerances.replay_rel_tl", "unknown key", "did you mean 'replay_rel_tol'"});
  expect_error(with([](auto& j) { j["run"]["budget"] = "many"; }), file, {"run.budget", "expected an integer"});
  expect_error(with([](auto& j) { j["format_version"] = 7; }), file, {"format_version", "expected 1"});
  expect_error(with([](auto& j) { j["solution"]["violations"] = 3; }), file, {"solution.violations", "does not match"});
  expect_error(with([](auto& j) { j["solution"]["params"].erase(0); }), file, {"solution.params", "expected 15 values"});
  expect_error(with([](auto& j) { j["solution"]["params"][0] = 99.0; }), file, {"solution.params", "outside"});
  expect_error(with([](auto& j) { j["solution"]["constraints"].erase(0); }), file,
               {"solution.constraints", "expected 32 values"});
  expect_error(with([](auto& j) { j["scenario"] = "no_such.yaml"; }), file, {"scenario", "no such scenario file"});
  expect_error(with([](auto& j) { j["run"]["algorithm"] = "cmaes12"; }), file, {"run.algorithm", "unknown optimizer"});
  expect_error(with([](auto& j) { j["kind"] = "replay"; }), file, {"run", "only an optimization baseline"});
  expect_error(with([](auto& j) { j["solution"]["fitness"] = nullptr; }), file, {"solution.fitness", "finite number"});

  // A scenario that does not parse is named through the baseline.
  const fs::path broken = r.dir / "broken.yaml";
  std::ofstream(broken) << "name: [\n";
  expect_error(with([](auto& j) { j["scenario"] = "broken.yaml"; }), file, {"scenario:", "broken.yaml"});
}

// clear_geometry: a check also fails when its solution's links touch an
// obstacle. The stored E1 best is safe at the paper's check points, yet its
// right hand ends inside the wall (docs/GEOMETRY.md); the RB1 start is clear.
TEST(Regression, ClearGeometryFailsASolutionWhoseLinksTouchAnObstacle) {
  const fs::path dir = fs::path(SAFEPRIO_SOURCE_DIR) / "assets" / "baselines";
  RegressionOptions replay_only;
  replay_only.replay_only = true;
  Baseline e1 = read_baseline((dir / "icub_e1.json").string());
  const BaselineOutcome unchecked = check_baseline(e1, replay_only);
  EXPECT_TRUE(unchecked.passed()) << describe(unchecked, unchecked.checks[0]);
  EXPECT_EQ(unchecked.checks[0].touches, -1);  // not asked: not audited
  e1.tolerances.clear_geometry = true;
  const BaselineOutcome touching = check_baseline(e1, replay_only);
  ASSERT_EQ(touching.checks.size(), 1u);
  EXPECT_FALSE(touching.passed());
  EXPECT_EQ(touching.checks[0].touches, 1);
  EXPECT_NE(touching.checks[0].reason.find("the stored solution touches an obstacle"), std::string::npos)
      << touching.checks[0].reason;
  EXPECT_NE(describe(touching, touching.checks[0]).find("GEOMETRY TOUCHES: closest r_hand to wall"), std::string::npos);
  EXPECT_EQ(regression_json({touching}, kProvenance)["baselines"][0]["checks"][0]["geometry_touches"], true);

  Baseline start = read_baseline((dir / "rb1_start.json").string());
  start.tolerances.clear_geometry = true;
  const BaselineOutcome clear = check_baseline(start, replay_only);
  EXPECT_TRUE(clear.passed()) << describe(clear, clear.checks[0]);
  EXPECT_EQ(clear.checks[0].touches, 0);
  EXPECT_NE(clear.checks[0].geometry.find("geometry clear"), std::string::npos);

  // The optimization check audits the new best; the flag round-trips.
  BaselineTolerances tolerances;
  tolerances.clear_geometry = true;
  const RunAndBaseline r = make_run("clear_geometry", tolerances);
  write_baseline(r.baseline);
  const Baseline back = read_baseline(r.baseline.file);
  EXPECT_TRUE(back.tolerances.clear_geometry);
  EXPECT_EQ(to_json(back)["tolerances"]["clear_geometry"], true);
  RegressionOptions options;
  options.run_dir = (r.dir / "check").string();
  const BaselineOutcome o = check_baseline(back, options);
  const CheckResult& oc = check_of(o, CheckKind::kOptimization);
  EXPECT_EQ(oc.touches, 0) << describe(o, oc);
  EXPECT_TRUE(o.passed()) << describe(o, oc);
  nlohmann::json j = to_json(back);
  j["tolerances"]["clear_geometry"] = "yes";
  expect_error(j, back.file, {"tolerances.clear_geometry", "expected true or false"});
}

void expect_read_error(const fs::path& path, const std::string& needle) {
  try {
    read_baseline(path.string());
    ADD_FAILURE() << "expected a BaselineError for " << path;
  } catch (const BaselineError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Regression, UnreadableBaselineFilesAreNamed) {
  const fs::path dir = fresh_dir("unreadable");
  expect_read_error(dir / "missing.json", "missing.json: cannot open");
  std::ofstream(dir / "corrupt.json") << "{\"format\": ";
  expect_read_error(dir / "corrupt.json", "corrupt.json: not valid JSON");
  std::ofstream(dir / "array.json") << "[1, 2]";
  expect_read_error(dir / "array.json", "array.json: (top level): expected an object");
}

// The bundled baselines still replay on this build (one 20 s rollout each).
TEST(Regression, BundledBaselinesReplay) {
  const fs::path dir = fs::path(SAFEPRIO_SOURCE_DIR) / "assets" / "baselines";
  int count = 0;
  RegressionOptions replay_only;
  replay_only.replay_only = true;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".json") continue;
    ++count;
    const BaselineOutcome o = check_baseline(read_baseline(entry.path().string()), replay_only);
    ASSERT_EQ(o.checks.size(), 1u);
    EXPECT_TRUE(o.passed()) << describe(o, o.checks[0]);
  }
  EXPECT_GE(count, 4);  // RB1 and RB2, each an optimization and a start baseline
}

}  // namespace
}  // namespace safeprio::engine
