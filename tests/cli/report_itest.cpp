// `safeprio report` on directories written by the real `bench analytic` and
// `optimize` subcommands.
#include "common/icub_e1.hpp"
#include "common/icub_standing.hpp"
#include "engine/scenario_support.hpp"
#include "reports/test_images.hpp"
#include "safeprio/reports/csv.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace safeprio::reports {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports_itest" / name;
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  return dir;
}

std::string slurp(const fs::path& p) { return testing::read_all(p); }

int run(const std::string& args, const fs::path& log) {
  const std::string cmd = std::string("\"") + SAFEPRIO_EXE + "\" " + args + " > \"" + log.string() + "\" 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void expect_pngs(const fs::path& dir, const std::vector<std::string>& names) {
  const std::string md = slurp(dir / "report.md");
  for (const auto& n : names) {
    const cv::Mat img = testing::load(dir / n);
    ASSERT_FALSE(img.empty()) << n;
    EXPECT_GT(testing::ink_fraction(img), 0.01) << n;
    EXPECT_THAT(md, HasSubstr("![" + n + "](" + n + ")"));
  }
}

int orange_pixels(const fs::path& png) {
  const cv::Mat film = testing::load(png);
  int orange = 0;
  for (int y = 0; y < film.rows; ++y) {
    for (int x = 0; x < film.cols; ++x) {
      const Color c = testing::pixel(film, x, y);
      orange += (c.r > 120 && c.g > 0.35 * c.r && c.g < 0.8 * c.r && c.b < 0.35 * c.r) ? 1 : 0;
    }
  }
  return orange;
}

TEST(ReportCli, BenchAnalyticDirectory) {
  const fs::path dir = fresh_dir("bench");
  ASSERT_EQ(run("bench analytic --problems TR2,g06 --reps 3 --budget 300 --threads 1 --no-report --out \"" +
                    dir.string() + "\"",
                dir.string() + ".bench.log"),
            0)
      << slurp(dir.string() + ".bench.log");
  ASSERT_EQ(run("report \"" + dir.string() + "\"", dir.string() + ".report.log"), 0) << slurp(dir.string() + ".report.log");
  // Per problem: metrics, convergence, and safety (best feasible value against unsafe evaluations).
  expect_pngs(dir, {"bench_TR2_metrics.png", "bench_TR2_convergence.png", "bench_TR2_safety.png",
                    "bench_g06_metrics.png", "bench_g06_convergence.png", "bench_g06_safety.png"});
  EXPECT_THAT(slurp(dir.string() + ".report.log"), HasSubstr("benchmark report: 8 files"));
}

TEST(ReportCli, OptimizeRunDirectory) {
  const fs::path dir = fresh_dir("rb1");
  const fs::path scenario = fs::path(SAFEPRIO_SOURCE_DIR) / "assets" / "scenarios" / "rb1.yaml";
  ASSERT_TRUE(fs::exists(scenario)) << scenario;
  ASSERT_EQ(run("optimize \"" + scenario.string() + "\" --budget 12 --reps 2 --threads 2 --quiet --no-report --out \"" +
                    dir.string() + "\"",
                dir.string() + ".optimize.log"),
            0)
      << slurp(dir.string() + ".optimize.log");
  ASSERT_EQ(run("report \"" + dir.string() + "\"", dir.string() + ".report.log"), 0) << slurp(dir.string() + ".report.log");
  expect_pngs(dir, {"convergence.png", "priorities.png", "torques.png", "joints.png", "errors_distances.png",
                    "paths.png", "filmstrip.png", "cmaes.png", "summary.png"});
  const std::string md = slurp(dir / "report.md");
  EXPECT_THAT(md, HasSubstr("# Run report: rb1"));
  // The animation of the best RB1 rollout: a WebP file (RIFF....WEBP with an
  // ANIM chunk), shown inline; tests/reports/animation_test.cpp decodes one.
  const std::string webp = slurp(dir / "animation.webp");
  ASSERT_GT(webp.size(), 1000u);
  EXPECT_EQ(webp.substr(0, 4), "RIFF");
  EXPECT_EQ(webp.substr(8, 4), "WEBP");
  EXPECT_NE(webp.find("ANIM"), std::string::npos);
  EXPECT_THAT(md, HasSubstr("![animation.webp](animation.webp)"));
  EXPECT_THAT(md, HasSubstr("| frames | 81 of 480 × 400 px, 100 ms each |"));  // 0, 0.25, ..., 20 s
  // The same frames as an MP4 where OpenCV's video backend has an encoder
  // (tests/reports/animation_test.cpp decodes one); otherwise report.md says why.
  if (md.find("**No MP4:**") == std::string::npos) {
    EXPECT_THAT(md, HasSubstr("[animation.mp4](animation.mp4)"));
    EXPECT_GT(slurp(dir / "animation.mp4").size(), 1000u);
  }
  // The robot itself is in the filmstrip (orange collision shapes), not only markers.
  if (md.find("robot meshes unavailable") == std::string::npos) {
    EXPECT_GT(orange_pixels(dir / "filmstrip.png"), 5000);
  }
}

// A robust run (K = 8 rollouts per candidate): optimize re-simulates the best
// on its 8 training perturbations into robust_rollouts.csv, and the report
// draws them as bands (robustness.png) and as paths; a K = 1 run of the same
// scenario writes neither.
TEST(ReportCli, RobustRunShowsTheBestOverItsKRollouts) {
  const fs::path dir = fresh_dir("rb1_robust");
  fs::create_directories(dir);
  auto scenario = [&](const std::string& name, const std::string& rollouts) {
    std::string text = engine::testing::with_absolute_urdf(engine::testing::short_rb("rb1_robust", "1"));
    const std::string k = "rollouts: 8";
    text.replace(text.find(k), k.size(), "rollouts: " + rollouts);
    std::ofstream(dir / (name + ".yaml")) << text;
    return (dir / (name + ".yaml")).string();
  };
  const fs::path robust = dir / "k8", nominal = dir / "k1";
  for (const auto& [run_dir, k] : {std::pair{robust, "8"}, std::pair{nominal, "1"}}) {
    ASSERT_EQ(run("optimize \"" + scenario(run_dir.filename().string(), k) +
                      "\" --budget 4 --threads 2 --quiet --no-report --out \"" + run_dir.string() + "\"",
                  run_dir.string() + ".optimize.log"),
              0)
        << slurp(run_dir.string() + ".optimize.log");
    ASSERT_EQ(run("report \"" + run_dir.string() + "\"", run_dir.string() + ".report.log"), 0)
        << slurp(run_dir.string() + ".report.log");
  }

  // The band data: K series, the nominal one (rollout 0) best_rollout.csv's
  // rows exactly (17 significant digits: the same doubles).
  const std::string best = slurp(robust / "best_rollout.csv");
  const std::string stacked = slurp(robust / "robust_rollouts.csv");
  std::istringstream best_lines(best), stacked_lines(stacked);
  std::string best_header, stacked_header, line;
  std::getline(best_lines, best_header);
  std::getline(stacked_lines, stacked_header);
  EXPECT_EQ(stacked_header, "rollout," + best_header);
  std::vector<std::string> nominal_rows;
  std::vector<int> rows_per_rollout(8, 0);
  while (std::getline(stacked_lines, line)) {
    const int k = std::stoi(line.substr(0, line.find(',')));
    ASSERT_GE(k, 0);
    ASSERT_LT(k, 8);
    ++rows_per_rollout[static_cast<std::size_t>(k)];
    if (k == 0) nominal_rows.push_back(line.substr(line.find(',') + 1));
  }
  std::vector<std::string> best_rows;
  while (std::getline(best_lines, line)) best_rows.push_back(line);
  ASSERT_FALSE(best_rows.empty());
  EXPECT_EQ(nominal_rows, best_rows);
  for (int k = 0; k < 8; ++k) EXPECT_GT(rows_per_rollout[static_cast<std::size_t>(k)], 0) << "rollout " << k;
  const CsvTable table = CsvTable::read(robust / "robust_rollouts.csv");
  // Perturbed rollouts differ from the nominal one.
  const std::vector<std::string> q_cols = table.names_with_prefix("q_");
  ASSERT_FALSE(q_cols.empty());
  const auto& q = table.column(q_cols.front());
  const auto& k_col = table.column("rollout");
  const std::size_t n0 = static_cast<std::size_t>(rows_per_rollout[0]);
  const std::size_t n1 = static_cast<std::size_t>(rows_per_rollout[1]);
  ASSERT_LE(n0 + n1, q.size());
  EXPECT_EQ(k_col[n0], 1.0);
  EXPECT_NE(q[n0 + n1 - 1], q[n0 - 1]) << "rollout 1 ends where the nominal one does";

  // robustness.png: the fitness panel, one band panel per task error and four
  // margins, two columns of 300 px rows.
  int tasks = 0;
  for (std::size_t at = best_header.find(",err_"); at != std::string::npos; at = best_header.find(",err_", at + 1)) ++tasks;
  ASSERT_GT(tasks, 0);
  const int rows = (1 + tasks + 4 + 1) / 2;
  expect_pngs(robust, {"robustness.png", "paths.png", "summary.png"});
  const cv::Mat bands = testing::load(robust / "robustness.png");
  ASSERT_FALSE(bands.empty());
  EXPECT_EQ(bands.cols, 1300);
  EXPECT_EQ(bands.rows, 90 + 300 * rows);
  const std::string md = slurp(robust / "report.md");
  EXPECT_THAT(md, HasSubstr("| rollouts per candidate K | 8 "));
  EXPECT_THAT(md, HasSubstr("perturbed training rollouts"));  // the paths figure's caption
  EXPECT_THAT(md, HasSubstr("worst torque margin over the 8 rollouts"));
  EXPECT_THAT(md, HasSubstr("rollouts with a violated constraint"));
  // The K paths make paths.png differ from one drawn without them.
  const fs::path copy = dir / "k8_without";
  fs::create_directories(copy);
  for (const char* f : {"result.json", "log.csv", "best_rollout.csv", "config.yaml"}) fs::copy_file(robust / f, copy / f);
  ASSERT_EQ(run("report \"" + copy.string() + "\"", copy.string() + ".report.log"), 0) << slurp(copy.string() + ".report.log");
  const cv::Mat with = testing::load(robust / "paths.png"), without = testing::load(copy / "paths.png");
  ASSERT_EQ(with.size(), without.size());
  EXPECT_GT(cv::norm(with, without, cv::NORM_L1), 0.0);
  EXPECT_FALSE(fs::exists(copy / "robustness.png"));

  // K = 1: no band data, no band figure, report.md as for any run.
  EXPECT_FALSE(fs::exists(nominal / "robust_rollouts.csv"));
  EXPECT_FALSE(fs::exists(nominal / "robustness.png"));
  EXPECT_THAT(slurp(nominal / "report.md"), ::testing::Not(HasSubstr("robustness.png")));
  expect_pngs(nominal, {"paths.png", "summary.png"});
}

// The paper's E1 on the real iCub, coordinates in the sole frame: the report
// finds the meshes through the scenario's robot.packages (relative to the
// scenario file) or, without them, through `report --package`.
TEST(ReportCli, IcubRunShowsTheRobotThroughTheScenariosPackages) {
  const fs::path icub = fs::path(SAFEPRIO_SOURCE_DIR) / ".." / "shared" / "real-models" / "icub";
  if (!fs::exists(icub / "model.urdf")) GTEST_SKIP() << "no iCub model at " << icub << " (../shared/real-models/icub is absent)";
  ::unsetenv("SAFEPRIO_PACKAGE_PATH");
  ::unsetenv("ROS_PACKAGE_PATH");
  const fs::path dir = fresh_dir("icub_e1");
  fs::create_directories(dir);
  const std::string feasible_start = "start: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 14, 14, 14, 14, 14]";
  auto scenario = [&](const std::string& name, const std::string& packages) {
    std::string text = test::icub_e1_text(fs::absolute(icub).lexically_normal().string(), true, packages);
    text.replace(text.find("start: ["), text.find("]", text.find("start: [")) + 1 - text.find("start: ["), feasible_start);
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const std::string relative = fs::relative(icub, dir).string();
  for (const auto& [name, packages] : {std::pair<std::string, std::string>{"with_packages", relative}, {"bare", "none"}}) {
    const fs::path run_dir = dir / name;
    // Every command reads the robot's meshes (docs/ROBOTS.md): the bare run
    // finds them through the environment, which the reports below lack.
    if (name == "bare") ::setenv("SAFEPRIO_PACKAGE_PATH", ("iCub=" + icub.string()).c_str(), 1);
    ASSERT_EQ(run("optimize \"" + scenario(name + ".yaml", packages) + "\" --budget 2 --threads 1 --quiet --no-report --out \"" +
                      run_dir.string() + "\"",
                  run_dir.string() + ".optimize.log"),
              0)
        << slurp(run_dir.string() + ".optimize.log");
    ::unsetenv("SAFEPRIO_PACKAGE_PATH");
  }
  ASSERT_EQ(run("report \"" + (dir / "with_packages").string() + "\"", dir / "with.report.log"), 0);
  EXPECT_THAT(slurp(dir / "with_packages" / "report.md"), ::testing::Not(HasSubstr("robot meshes unavailable")));
  EXPECT_GT(orange_pixels(dir / "with_packages" / "filmstrip.png"), 5000);

  ASSERT_EQ(run("report \"" + (dir / "bare").string() + "\"", dir / "bare.report.log"), 0);
  EXPECT_THAT(slurp(dir / "bare" / "report.md"), ::testing::AllOf(HasSubstr("package 'iCub' of URI"), HasSubstr("is not known")));
  ASSERT_EQ(run("report \"" + (dir / "bare").string() + "\" --package iCub=\"" + icub.string() + "\"", dir / "bare.report.log"), 0)
      << slurp(dir / "bare.report.log");
  EXPECT_THAT(slurp(dir / "bare" / "report.md"), ::testing::Not(HasSubstr("robot meshes unavailable")));
  EXPECT_GT(orange_pixels(dir / "bare" / "filmstrip.png"), 5000);
}

// A standing whole-body iCub (floating base, two soles): the run report adds
// balance.png, and its filmstrip stands the robot on the ground with its soles.
TEST(ReportCli, StandingRunHasABalanceFigureAndTheGroundInTheFilmstrip) {
  const fs::path dir = fresh_dir("standing");
  fs::create_directories(dir.parent_path());
  const fs::path scenario = dir.string() + ".yaml";
  std::ofstream(scenario) << test::icub_standing_text(SAFEPRIO_SOURCE_DIR, "0.5");
  ASSERT_EQ(run("optimize \"" + scenario.string() + "\" --budget 3 --threads 1 --quiet --no-report --out \"" +
                    dir.string() + "\"",
                dir.string() + ".optimize.log"),
            0)
      << slurp(dir.string() + ".optimize.log");
  ASSERT_EQ(run("report \"" + dir.string() + "\"", dir.string() + ".report.log"), 0) << slurp(dir.string() + ".report.log");
  expect_pngs(dir, {"balance.png", "filmstrip.png"});
  const std::string md = slurp(dir / "report.md");
  // Both feet carry the robot (half its weight each, about 160 N), nothing lifts.
  for (const char* foot : {"r_sole_contact", "l_sole_contact"}) {
    const std::string key = std::string("| least normal force, ") + foot + " | ";
    const auto at = md.find(key);
    ASSERT_NE(at, std::string::npos) << key;
    EXPECT_GT(std::stod(md.substr(at + key.size())), 100.0) << foot;
  }
  EXPECT_THAT(md, HasSubstr("| balance | no fall, no foot lifts"));
  EXPECT_GT(orange_pixels(dir / "filmstrip.png"), 5000);
  // The ground (its unshaded fill) and the soles' outlines are in the filmstrip.
  const cv::Mat film = testing::load(dir / "filmstrip.png");
  EXPECT_GT(testing::count_color(film, Color{214, 222, 205}, 2), 20000);
  EXPECT_GT(testing::count_color(film, Color{80, 90, 105}, 8), 300);
}

// The figure's violated balance constraints are the engine's: limits that
// the standing iCub's steady state breaks (each sole carries ~160 N < 200 N,
// its CoP is ~4 mm off the sole's midline > 0.049 − 0.048 m, the CoM is
// less than 0.2 m inside the support polygon, the base stands at 0.63 m,
// below a fall threshold of 0.7 m) and limits it keeps (the CoP's x, the
// friction cone).
TEST(ReportCli, TheBalanceFigureViolatesWhatTheEngineViolates) {
  const fs::path dir = fresh_dir("standing_violated");
  fs::create_directories(dir);
  const std::string limits =
      ", balance: {cop_margin: 0.048, friction_cone: true, min_normal_force: 200, com_margin: 0.2, min_base_height: 0.7}";
  std::ofstream(dir / "config.yaml") << test::icub_standing_text(SAFEPRIO_SOURCE_DIR, "0.5", limits);
  ASSERT_EQ(run("simulate \"" + (dir / "config.yaml").string() + "\" --params 0,0,0,0 --out \"" +
                    (dir / "best_rollout.csv").string() + "\"",
                dir.string() + ".simulate.log"),
            0)
      << slurp(dir.string() + ".simulate.log");
  ASSERT_EQ(run("report \"" + dir.string() + "\"", dir.string() + ".report.log"), 0) << slurp(dir.string() + ".report.log");
  // "  violated NAME = value" per violated constraint of the rollout.
  std::set<std::string> engine, figure;
  std::istringstream sim(slurp(dir.string() + ".simulate.log"));
  for (std::string line; std::getline(sim, line);) {
    const std::string key = "  violated ";
    if (line.rfind(key, 0) == 0) engine.insert(line.substr(key.size(), line.find(" = ") - key.size()));
  }
  // "| violated samples of NAME | N (first at ...) |" per balance constraint of the figure.
  std::istringstream md(slurp(dir / "report.md"));
  int rows = 0;
  for (std::string line; std::getline(md, line);) {
    const std::string key = "| violated samples of ";
    if (line.rfind(key, 0) != 0) continue;
    ++rows;
    const auto bar = line.find(" | ", key.size());
    if (std::stol(line.substr(bar + 3)) > 0) figure.insert(line.substr(key.size(), bar - key.size()));
  }
  EXPECT_EQ(rows, 10);  // 4 per foot and the two whole-body rows
  const std::set<std::string> expected{"cop_y:r_sole_contact",         "cop_y:l_sole_contact", "normal_force:r_sole_contact",
                                       "normal_force:l_sole_contact", "com_support",          "base_height"};
  EXPECT_EQ(engine, expected) << slurp(dir.string() + ".simulate.log");
  EXPECT_EQ(figure, expected) << slurp(dir / "report.md");
  // The base below the fall threshold is a fall, by the scenario's own detector.
  EXPECT_THAT(slurp(dir / "report.md"), HasSubstr("| balance | THE ROBOT FALLS at t = 0 s (base below the threshold)"));
}

}  // namespace
}  // namespace safeprio::reports
