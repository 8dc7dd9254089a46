// `safeprio regress` end to end: baselines created from a run and from a
// start, exit codes 0/1/2 with the baseline and check named, --out files,
// --update round trip, and the bundled baselines' replay on this build.
#include "engine/regression_support.hpp"

#include <gtest/gtest.h>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using testing::CommandRun;
using testing::fresh_dir;
using testing::read_json;
using testing::run_safeprio;
using testing::write_json;

bool contains(const std::string& text, const std::string& needle) { return text.find(needle) != std::string::npos; }

// A short RB1 run and the optimization baseline `name`.json made from it.
fs::path baseline_from_run(const fs::path& dir, const std::string& name) {
  const fs::path scenario = testing::write_short_rb1(dir);
  const fs::path run = dir / "run";
  const CommandRun opt = run_safeprio("optimize " + scenario.string() + " --quiet --no-report --out " + run.string());
  EXPECT_EQ(opt.exit_code, 0) << opt.output;
  const fs::path baseline = dir / (name + ".json");
  const CommandRun made = run_safeprio("regress " + baseline.string() + " --create " + run.string());
  EXPECT_EQ(made.exit_code, 0) << made.output;
  return baseline;
}

TEST(RegressCli, BaselineFromARunPassesAndWritesTheRunDirectory) {
  const fs::path dir = fresh_dir("cli_pass");
  const fs::path baseline = baseline_from_run(dir, "short");
  const nlohmann::json b = read_json(baseline);
  EXPECT_EQ(b["scenario"], "short_rb1.yaml");
  EXPECT_EQ(b["run"]["budget"], 12);
  EXPECT_NE(b["provenance"]["commit"], "");
  EXPECT_EQ(b["solution"]["fitness"], read_json(dir / "run" / "result.json")["best_fitness"]);

  // --create does not replace a baseline unless --force.
  const std::string stored = testing::read_text(baseline.string());
  const CommandRun again = run_safeprio("regress " + baseline.string() + " --create " + (dir / "run").string());
  EXPECT_EQ(again.exit_code, 2) << again.output;
  EXPECT_TRUE(contains(again.output, baseline.string() + ": exists already")) << again.output;
  EXPECT_EQ(testing::read_text(baseline.string()), stored);
  const CommandRun forced =
      run_safeprio("regress " + baseline.string() + " --create " + (dir / "run").string() + " --force");
  EXPECT_EQ(forced.exit_code, 0) << forced.output;
  EXPECT_FALSE(read_json(baseline)["tolerances"].contains("clear_geometry"));
  // --clear-geometry asks every check for the whole-geometry audit too.
  const fs::path audited = dir / "audited.json";
  const CommandRun create_audited =
      run_safeprio("regress " + audited.string() + " --create " + (dir / "run").string() + " --clear-geometry");
  ASSERT_EQ(create_audited.exit_code, 0) << create_audited.output;
  EXPECT_EQ(read_json(audited)["tolerances"]["clear_geometry"], true);
  const CommandRun check_audited = run_safeprio("regress " + audited.string() + " --replay-only");
  EXPECT_EQ(check_audited.exit_code, 0) << check_audited.output;
  EXPECT_TRUE(contains(check_audited.output, "geometry clear: closest link_")) << check_audited.output;

  const fs::path out = dir / "out";
  const CommandRun r = run_safeprio("regress " + baseline.string() + " --threads 2 --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "PASS " + baseline.string() + " replay: ")) << r.output;
  EXPECT_TRUE(contains(r.output, "PASS " + baseline.string() + " optimization: ")) << r.output;
  EXPECT_TRUE(contains(r.output, "2 checks: 2 passed, 0 failed")) << r.output;
  const nlohmann::json summary = read_json(out / "regression.json");
  EXPECT_EQ(summary["passed"], true);
  EXPECT_EQ(summary["baselines"][0]["checks"][1]["check"], "optimization");
  EXPECT_EQ(summary["baselines"][0]["checks"][1]["difference"], 0.0);
  // The re-run's directory is a normal run directory: the same result as the original run.
  const nlohmann::json rerun = read_json(out / "short" / "result.json");
  EXPECT_EQ(rerun["best_params"], read_json(dir / "run" / "result.json")["best_params"]);
}

TEST(RegressCli, TamperedFitnessFailsWithinTolerancePasses) {
  const fs::path dir = fresh_dir("cli_tamper");
  const fs::path baseline = baseline_from_run(dir, "tampered");
  nlohmann::json b = read_json(baseline);
  const double phi = b["solution"]["fitness"];

  b["solution"]["fitness"] = phi * (1.0 + 1e-6);
  write_json(baseline, b);
  CommandRun r = run_safeprio("regress " + baseline.string() + " --replay-only");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "FAIL " + baseline.string() + " replay: ")) << r.output;
  EXPECT_TRUE(contains(r.output, "1 checks: 0 passed, 1 failed")) << r.output;

  b["solution"]["fitness"] = phi * (1.0 + 1e-10);
  write_json(baseline, b);
  r = run_safeprio("regress " + baseline.string() + " --replay-only");
  EXPECT_EQ(r.exit_code, 0) << r.output;

  // Update round trip: the stored φ is rewritten from the new run, the
  // tolerances stay, and the baseline passes again.
  b["solution"]["fitness"] = phi + 1.0;
  b["tolerances"]["fitness_drop_tol"] = 0.03;
  write_json(baseline, b);
  r = run_safeprio("regress " + baseline.string() + " --update");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "FAIL " + baseline.string() + " optimization: ")) << r.output;
  EXPECT_TRUE(contains(r.output, "updated " + baseline.string())) << r.output;
  const nlohmann::json updated = read_json(baseline);
  EXPECT_EQ(updated["solution"]["fitness"], phi);
  EXPECT_EQ(updated["tolerances"]["fitness_drop_tol"], 0.03);
  r = run_safeprio("regress " + baseline.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(RegressCli, BadBaselinesExitWithCodeTwoAndNameTheFile) {
  const fs::path dir = fresh_dir("cli_bad");
  const fs::path good = baseline_from_run(dir, "good");
  const nlohmann::json b = read_json(good);

  const CommandRun missing = run_safeprio("regress " + (dir / "missing.json").string());
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_TRUE(contains(missing.output, "missing.json: cannot open")) << missing.output;

  std::ofstream(dir / "corrupt.json") << "{ \"format\": \"safeprio-baseline\", ";
  const CommandRun corrupt = run_safeprio("regress " + (dir / "corrupt.json").string());
  EXPECT_EQ(corrupt.exit_code, 2) << corrupt.output;
  EXPECT_TRUE(contains(corrupt.output, "corrupt.json: not valid JSON")) << corrupt.output;

  nlohmann::json unknown = b;
  unknown["solution"]["fitnes"] = 1.0;
  write_json(dir / "unknown.json", unknown);
  // Bad input is found before the good baseline's checks run.
  const CommandRun u = run_safeprio("regress " + good.string() + " " + (dir / "unknown.json").string());
  EXPECT_EQ(u.exit_code, 2) << u.output;
  EXPECT_TRUE(contains(u.output, "unknown.json: solution.fitnes: unknown key")) << u.output;
  EXPECT_FALSE(contains(u.output, "PASS")) << u.output;

  nlohmann::json no_scenario = b;
  no_scenario["scenario"] = "gone.yaml";
  write_json(dir / "no_scenario.json", no_scenario);
  const CommandRun s = run_safeprio("regress " + (dir / "no_scenario.json").string());
  EXPECT_EQ(s.exit_code, 2) << s.output;
  EXPECT_TRUE(contains(s.output, "no_scenario.json: scenario: no such scenario file")) << s.output;
}

TEST(RegressCli, BundledBaselinesReplayOnThisBuild) {
  const std::string dir = SAFEPRIO_SOURCE_DIR "/assets/baselines/";
  const fs::path out = fresh_dir("cli_bundled");
  const CommandRun r = run_safeprio("regress " + dir + "rb1.json " + dir + "rb1_start.json " + dir + "rb2.json " + dir +
                                    "rb2_start.json " + dir + "icub_e1_geometry.json " + dir +
                                    "icub_e2_geometry.json " + dir + "icub_e1_standing.json " + dir +
                                    "icub_e2_standing.json --replay-only --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "8 checks: 8 passed, 0 failed")) << r.output;
  EXPECT_EQ(read_json(out / "regression.json")["passed"], true);
}

}  // namespace
}  // namespace safeprio::engine
