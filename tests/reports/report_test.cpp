#include "safeprio/reports/report.hpp"

#include "reports/synthetic_dirs.hpp"
#include "reports/test_images.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace safeprio::reports {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

const std::vector<std::string> kRunFigures{"convergence.png", "priorities.png",  "torques.png",
                                           "joints.png",      "errors_distances.png", "paths.png",
                                           "filmstrip.png",   "cmaes.png",       "summary.png"};

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string slurp(const fs::path& p) { return testing::read_all(p); }

// Every PNG decodes, is a real image and is not blank.
void expect_images(const std::vector<fs::path>& files) {
  for (const auto& f : files) {
    if (f.extension() != ".png") continue;
    const cv::Mat img = testing::load(f);
    ASSERT_FALSE(img.empty()) << f;
    EXPECT_GE(img.cols, 600) << f;
    EXPECT_GE(img.rows, 300) << f;
    EXPECT_GT(testing::ink_fraction(img), 0.01) << f;
  }
}

std::vector<std::string> names(const std::vector<fs::path>& files) {
  std::vector<std::string> out;
  for (const auto& f : files) out.push_back(f.filename().string());
  return out;
}

TEST(Report, EveryRunFigureIsProducedForASyntheticRunDirectory) {
  const fs::path dir = fresh_dir("run_full");
  testing::write_run_dir(dir);
  EXPECT_EQ(detect_directory(dir), DirectoryKind::kRun);
  const auto files = write_report(dir);
  std::vector<std::string> expected = kRunFigures;
  expected.push_back("animation.webp");
  // The MP4 exists where OpenCV's video backend has an encoder (animation_test decodes it).
  if (fs::exists(dir / "animation.mp4")) expected.push_back("animation.mp4");
  expected.push_back("report.md");
  expected.push_back("report.html");
  EXPECT_EQ(names(files), expected);
  expect_images(files);
  const std::string md = slurp(dir / "report.md");
  for (const auto& f : kRunFigures) EXPECT_THAT(md, HasSubstr("![" + f + "](" + f + ")"));
  EXPECT_THAT(md, HasSubstr("![animation.webp](animation.webp)"));
  EXPECT_THAT(md, HasSubstr("| best fitness φ | -0.4 |"));
  EXPECT_THAT(md, HasSubstr("closest approach"));
  EXPECT_THAT(md, HasSubstr("robot meshes unavailable"));  // no RobotGeometry given
}

TEST(Report, RunFiguresQuoteNumbersComputedFromTheFiles) {
  const fs::path dir = fresh_dir("run_numbers");
  testing::SyntheticRun cfg;
  testing::write_run_dir(dir, cfg);
  const RunData run = load_run(dir);
  ASSERT_TRUE(run.result && run.log && run.rollout) << run.result_error << run.log_error << run.rollout_error;
  const auto figs = run_figures(run);
  ASSERT_EQ(figs.size(), kRunFigures.size());
  // The synthetic distances are clearance + 0.02 + c·(t − 1)²: closest 0.07 m at t = 1 s.
  bool found = false;
  for (const auto& [what, value] : figs[4].numbers) {
    if (what == "closest approach") {
      found = true;
      EXPECT_THAT(value, HasSubstr("0.07 m"));
      EXPECT_THAT(value, HasSubstr("t = 1 s"));
    }
  }
  EXPECT_TRUE(found);
  // Torques are 0.7 · effort · sin(...): 70 % of the limit at most.
  for (const auto& [what, value] : figs[2].numbers) {
    if (what.rfind("peak |u|", 0) == 0) {
      EXPECT_THAT(value, HasSubstr("% of the limit"));
    }
  }
}

TEST(Report, EveryBenchmarkFigureIsProducedForASyntheticBenchmarkDirectory) {
  const fs::path dir = fresh_dir("bench");
  testing::write_bench_dir(dir);
  EXPECT_EQ(detect_directory(dir), DirectoryKind::kBenchmark);
  const auto files = write_report(dir);
  EXPECT_EQ(names(files), (std::vector<std::string>{"bench_g06_metrics.png", "bench_g06_convergence.png",
                                                    "bench_g06_safety.png", "bench_TR2_metrics.png",
                                                    "bench_TR2_convergence.png", "bench_TR2_safety.png", "report.md",
                                                    "report.html"}));
  expect_images(files);
  const std::string md = slurp(dir / "report.md");
  EXPECT_THAT(md, HasSubstr("| g06 | slsqp | 7 |"));
  EXPECT_THAT(md, HasSubstr("![bench_TR2_metrics.png](bench_TR2_metrics.png)"));
  // The rule the runs were judged by is stated, from results.json.
  EXPECT_THAT(md, HasSubstr("≤ τ = 1e-08 (absolute"));
  EXPECT_THAT(md, HasSubstr("f − f* ≤ 1e-06·max(1, |f*|)"));
  EXPECT_THAT(md, HasSubstr("| feasibility tolerance τ (m2 ≤ τ) | 1e-08 |"));
}

TEST(Report, SameDirectoryGivesTheSameBytes) {
  const fs::path a = fresh_dir("det_a"), b = fresh_dir("det_b");
  testing::write_run_dir(a);
  testing::write_run_dir(b);
  const auto fa = write_report(a);
  const auto fb = write_report(b);
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i) {
    if (fa[i].extension() == ".png" || fa[i].extension() == ".webp") {
      EXPECT_EQ(slurp(fa[i]), slurp(fb[i])) << fa[i].filename();
    }
  }
}

TEST(Report, MissingFilesGiveFiguresThatSayWhatIsMissing) {
  const fs::path dir = fresh_dir("run_log_only");
  testing::write_file(dir / "log.csv", testing::log_csv({}));
  const auto files = write_report(dir);
  EXPECT_EQ(files.size(), kRunFigures.size() + 2);
  expect_images(files);
  const std::string md = slurp(dir / "report.md");
  EXPECT_THAT(md, HasSubstr("**Missing input:**"));
  EXPECT_THAT(md, HasSubstr("best_rollout.csv: missing or unreadable"));
  EXPECT_THAT(md, HasSubstr("result.json: missing or unreadable"));
  // The message boxes are drawn (vermillion frame) in a figure built only from the rollout.
  EXPECT_GT(testing::count_color(testing::load(dir / "priorities.png"), colors::kVermillion, 10), 100);
}

TEST(Report, EmptyCsvNaNValuesAndNoRepetitionsDoNotBreakTheReport) {
  const fs::path dir = fresh_dir("run_corrupt");
  testing::SyntheticRun cfg;
  cfg.reps = 1;
  auto result = testing::run_result_json(cfg);
  result["repetitions"] = nlohmann::json::array();
  testing::write_file(dir / "result.json", result.dump());
  testing::write_file(dir / "best_rollout.csv", "");
  // A log whose fitness is NaN throughout and without a rep column.
  testing::write_file(dir / "log.csv",
                      "iteration,evaluations,sigma,axis_ratio,fitness,best_fitness,best_feasible_fitness,violation\n"
                      "0,10,nan,nan,nan,nan,nan,nan\n1,20,nan,nan,nan,nan,nan,nan\n");
  const auto files = write_report(dir);
  EXPECT_EQ(files.size(), kRunFigures.size() + 2);
  expect_images(files);
  const std::string md = slurp(dir / "report.md");
  EXPECT_THAT(md, HasSubstr("best_rollout.csv: empty file"));
  EXPECT_THAT(md, HasSubstr("no repetitions"));
  const RunData run = load_run(dir);
  const auto figs = run_figures(run);
  EXPECT_FALSE(figs[1].problems.empty());  // priorities need the rollout
}

TEST(Report, CorruptResultJsonIsReportedNotFatal) {
  const fs::path dir = fresh_dir("run_bad_json");
  testing::write_run_dir(dir);
  testing::write_file(dir / "result.json", "{ \"scenario\": ");
  const RunData run = load_run(dir);
  EXPECT_FALSE(run.result);
  EXPECT_THAT(run.result_error, HasSubstr("result.json: not valid JSON"));
  const auto files = write_report(dir);
  expect_images(files);
}

TEST(Report, WrongTypesInResultJsonNameTheKey) {
  auto j = testing::run_result_json({});
  j["model"]["joints"][2]["effort"] = "a lot";
  try {
    parse_run_result(j.dump(), "r/result.json");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("r/result.json: model.joints[2]: 'effort': expected a number"));
  }
}

TEST(Report, DirectoriesThatAreNeitherRunNorBenchmarkAreRejectedClearly) {
  const fs::path dir = fresh_dir("empty");
  try {
    write_report(dir);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("neither a benchmark directory (results.json) nor a run directory"));
  }
  EXPECT_THROW(detect_directory(dir / "nope"), InputError);
  const fs::path bad = fresh_dir("bench_bad");
  testing::write_file(bad / "results.json", "[1, 2");
  EXPECT_THROW(write_report(bad), InputError);
  testing::write_file(bad / "results.json", R"({"runs": [{"problem": "g06"}]})");
  try {
    write_report(bad);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("runs[0]: 'problem' and 'algo' are required"));
  }
}

TEST(Report, BenchmarkWithoutRunsStillGivesAFigure) {
  const fs::path dir = fresh_dir("bench_empty");
  testing::write_file(dir / "results.json", R"({"problems": [], "algos": [], "runs": []})");
  const auto files = write_report(dir);
  ASSERT_EQ(files.size(), 3u);
  expect_images(files);
}

/// A synthetic g06 benchmark of one algorithm whose best has summed violation
/// `violation` in every trace row.
nlohmann::json g06_with_violation(const std::string& algo, double violation) {
  testing::SyntheticBench cfg;
  cfg.problems = {"g06"};
  cfg.algos = {algo};
  auto j = testing::bench_results_json(cfg);
  for (auto& run : j["runs"]) {
    for (auto& row : run["trace"]) row[2] = violation;
  }
  return j;
}

TEST(Report, TraceRowsAreFeasibleByTheStatedTolerance) {
  auto j = g06_with_violation("slsqp", 3e-9);  // inside τ = 1e-8
  auto final_median = [](const nlohmann::json& results) {
    const auto figs = bench_figures(parse_bench_results(results.dump(), "results.json"));
    for (const auto& [what, value] : figs.at(1).numbers) {
      if (what == "final median f − f*, slsqp") return value;
    }
    return std::string("absent");
  };
  EXPECT_NE(final_median(j), "no feasible point in half the runs");
  j["feasibility_tolerance"] = 1e-9;  // now 3e-9 is a violation
  EXPECT_EQ(final_median(j), "no feasible point in half the runs");
  j.erase("feasibility_tolerance");   // an older file: g <= 0 exactly
  EXPECT_EQ(final_median(j), "no feasible point in half the runs");
  EXPECT_TRUE(std::isnan(parse_bench_results(j.dump(), "results.json").feasibility_tolerance));
}

TEST(Report, BenchmarkTableCountsUnsafeEvaluationsAndTouchingBests) {
  testing::SyntheticBench cfg;
  cfg.problems = {"rb1"};
  cfg.algos = {"m"};
  auto j = testing::bench_results_json(cfg);
  j["kind"] = "robot";
  ASSERT_GE(j["runs"].size(), 2u);
  long evaluations = 0;
  for (std::size_t i = 0; i < j["runs"].size(); ++i) {
    auto& run = j["runs"][i];
    run["unsafe_evaluations"] = static_cast<long>(i);
    evaluations += run["evaluations"].get<long>();
    run["geometry"] = i == 1 ? nlohmann::json{{"touches", true}, {"summary", "GEOMETRY TOUCHES: closest link_6"}}
                             : nlohmann::json{{"touches", false}, {"summary", "geometry clear"}};
  }
  const long n = static_cast<long>(j["runs"].size());
  const fs::path dir = fresh_dir("bench_touching");
  testing::write_file(dir / "results.json", j.dump());
  write_report(dir);
  const std::string md = slurp(dir / "report.md");
  const std::string unsafe = std::to_string(n * (n - 1) / 2) + " of " + std::to_string(evaluations);
  EXPECT_THAT(md, HasSubstr("| " + unsafe));
  EXPECT_THAT(md, HasSubstr("| 1 of " + std::to_string(n) + " |"));
  EXPECT_THAT(md, HasSubstr("UNSAFE GEOMETRY.** 1 of " + std::to_string(n) + " bests of m on rb1"));
  EXPECT_THAT(md, HasSubstr("repetition " + j["runs"][1]["rep"].dump() + ": GEOMETRY TOUCHES: closest link_6"));
  // Not audited (an older file, or a robot whose geometry did not load): said so, no warning.
  for (auto& run : j["runs"]) run["geometry"] = nullptr;
  testing::write_file(dir / "results.json", j.dump());
  write_report(dir);
  EXPECT_THAT(slurp(dir / "report.md"), HasSubstr("| not audited |"));
  EXPECT_THAT(slurp(dir / "report.md"), Not(HasSubstr("UNSAFE GEOMETRY")));
  j["runs"][0]["geometry"] = 3;
  EXPECT_THROW(parse_bench_results(j.dump(), "results.json"), InputError);
}

TEST(Report, InfeasibleTracesCountAsWorstNotAsConverged) {
  const auto j = g06_with_violation("never-feasible", 1.0);  // the best is always infeasible
  const BenchData b = parse_bench_results(j.dump(), "results.json");
  const auto figs = bench_figures(b);
  ASSERT_EQ(figs.size(), 3u);
  bool found = false;
  for (const auto& [what, value] : figs[1].numbers) {
    if (what == "final median f − f*, never-feasible") {
      found = true;
      EXPECT_EQ(value, "no feasible point in half the runs");
    }
  }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace safeprio::reports
