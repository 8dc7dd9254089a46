// balance.png from a synthetic floating-base rollout whose every balance
// quantity and recorded constraint value is a known function of time, so the
// violated samples, the fall and where the marks land are known by hand;
// a lost foot is the one result.json's best_status names.
#include "safeprio/reports/report.hpp"

#include "reports/synthetic_dirs.hpp"
#include "reports/test_images.hpp"

#include <nlohmann/json.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <sstream>

namespace safeprio::reports {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Two feet, 0.2 × 0.1 m soles, μ = 0.5, 101 samples at t = 0, 0.01, …, 1 s.
// Row 0 holds no wrench (the recorder writes the previous step's: zero at t = 0).
//   r_sole: fn = 150 N, ft = 100 t + 0.5 (above μ fn = 75 from t = 0.75 s),
//           CoP (0.1 t + 0.0005, 0.01) (past the 0.01 m margin, x > 0.09, from t = 0.9 s)
//   l_sole: fn = max(0, 150.5 − 200 t) (below 10 N from t = 0.71 s, zero from t = 0.76 s), ft = 0, CoP 0
//   soles at (0, ∓0.1), yaw 0: support polygon x ∈ [−0.1, 0.1], y ∈ [−0.15, 0.15]
//   CoM (0.15 t + 0.001, 0): closer than 0.01 m to the edge x = 0.1 from t = 0.6 s
//   base_z = 0.601 − 0.5 max(0, t − 0.5): below 0.45 m from t = 0.81 s
// The g_NAME columns are the values the engine records for these limits
// (cop_margin 0.01, μ = 0.5, 10 N, com_margin 0.01, min_base_height
// `min_base_height`): its definitions (docs/ENGINE.md "Balance
// constraints") applied to these functions at each row's t, a foot with no
// normal force at its CoP constraints' h (0.1, 0.05).
struct Columns {
  bool com = true, soles = true, g = true;
  double min_base_height = 0.45;
  bool push = false;  // push_fx/fy/fz: (20, −5, 0) N on the rows t ∈ [0.2, 0.3) s, else 0
};

std::string floating_csv(const Columns& c) {
  std::ostringstream s;
  s << "t,q_a1,base_x,base_y,base_z,base_qx,base_qy,base_qz,base_qw";
  for (const char* f : {"r_sole", "l_sole"}) s << ",fn_" << f << ",ft_" << f << ",cop_x_" << f << ",cop_y_" << f;
  if (c.com) s << ",com_x,com_y,com_z";
  if (c.soles)
    for (const char* f : {"r_sole", "l_sole"}) s << ",sole_x_" << f << ",sole_y_" << f << ",sole_yaw_" << f;
  if (c.g) {
    for (const char* f : {"r_sole", "l_sole"})
      for (const char* g : {"cop_x:", "cop_y:", "friction:", "normal_force:"}) s << ",g_" << g << f;
    s << ",g_com_support,g_base_height";
  }
  if (c.push) s << ",push_fx,push_fy,push_fz";
  s << "\n";
  using testing::num;
  for (int k = 0; k <= 100; ++k) {
    const double t = k / 100.0;
    s << num(t) << ",0,0,0," << num(0.601 - 0.5 * std::max(0.0, t - 0.5)) << ",0,0,0,1";
    if (k == 0) {
      s << ",0,0,0,0,0,0,0,0";
    } else {
      s << ",150," << num(100 * t + 0.5) << "," << num(0.1 * t + 0.0005) << ",0.01";
      s << "," << num(std::max(0.0, 150.5 - 200 * t)) << ",0,0,0";
    }
    if (c.com) s << "," << num(0.15 * t + 0.001) << ",0,0.5";
    if (c.soles) s << ",0,-0.1,0,0,0.1,0";
    if (c.g) {
      const double fn_l = std::max(0.0, 150.5 - 200 * t);
      for (const double g : {0.1 * t + 0.0005 - 0.09, 0.01 - 0.04, 100 * t + 0.5 - 0.5 * 150, 10.0 - 150})
        s << "," << num(g);  // r_sole
      for (const double g : {fn_l > 0 ? -0.09 : 0.1, fn_l > 0 ? -0.04 : 0.05, -0.5 * fn_l, 10 - fn_l}) s << "," << num(g);
      // The CoM's depth in x ∈ [−0.1, 0.1], y ∈ [−0.15, 0.15]: to the edge x = 0.1.
      s << "," << num(0.01 - (0.1 - (0.15 * t + 0.001)));
      s << "," << num(c.min_base_height - (0.601 - 0.5 * std::max(0.0, t - 0.5)));
    }
    if (c.push) s << (k >= 20 && k < 30 ? ",20,-5,0" : ",0,0,0");
    s << "\n";
  }
  return s.str();
}

const char* kConfig =
    "name: synthetic_standing\n"
    "robot: {urdf: robot.urdf, base: floating}\n"
    "contacts:\n  friction: 0.5\n  ground_height: 0.0\n  feet:\n"
    "    - {frame: r_sole, size: [0.2, 0.1, 0.01]}\n    - {frame: l_sole, size: [0.2, 0.1, 0.01]}\n"
    "episode: {duration: 1, dt: 0.001}\n";
const char* kBalance =
    "constraints:\n  balance: {cop_margin: 0.01, friction_cone: true, min_normal_force: 10, com_margin: 0.01, "
    "min_base_height: 0.45}\n";

// `best_status`: result.json's (none: no result.json).
RunData floating_run(const std::string& name, const Columns& columns = {}, bool balance = true,
                     const std::optional<std::string>& best_status = std::nullopt) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  testing::write_file(dir / "config.yaml", std::string(kConfig) + (balance ? kBalance : ""));
  testing::write_file(dir / "best_rollout.csv", floating_csv(columns));
  if (best_status)
    testing::write_file(dir / "result.json",
                        nlohmann::json{{"scenario", "synthetic_standing"}, {"best_status", *best_status}}.dump());
  return load_run(dir);
}

std::string number(const ReportFigure& f, const std::string& what) {
  for (const auto& [w, v] : f.numbers)
    if (w == what) return v;
  return "(no number '" + what + "')";
}

int row_of(const Mapping& m, double y) { return static_cast<int>(std::floor(m.y_px(y))); }
int col_of(const Mapping& m, double x) { return static_cast<int>(std::floor(m.x_px(x))); }

TEST(BalanceFigure, CountsTheViolatedSamplesOfEveryBalanceConstraintFromTheirKnownTimes) {
  const RunData run = floating_run("balance_known");
  ASSERT_TRUE(run.rollout && run.scenario) << run.rollout_error << run.scenario_error;
  ASSERT_TRUE(balance_figure_applies(run));
  ASSERT_TRUE(run.scenario->balance.has_value());
  const ReportFigure f = balance_figure(run, run.scenario->balance);
  EXPECT_EQ(f.file, "balance.png");
  EXPECT_EQ(number(f, "violated samples of cop_x:r_sole"), "11 (first at t = 0.9 s)");
  EXPECT_EQ(number(f, "violated samples of cop_y:r_sole"), "0");  // |0.01| ≤ 0.05 − 0.01
  // A foot without contact has no CoP: both its CoP constraints count as violated.
  EXPECT_EQ(number(f, "violated samples of cop_x:l_sole"), "25 (first at t = 0.76 s)");
  EXPECT_EQ(number(f, "violated samples of cop_y:l_sole"), "25 (first at t = 0.76 s)");
  EXPECT_EQ(number(f, "violated samples of friction:r_sole"), "26 (first at t = 0.75 s)");
  EXPECT_EQ(number(f, "violated samples of friction:l_sole"), "0");
  EXPECT_EQ(number(f, "violated samples of normal_force:r_sole"), "0");
  EXPECT_EQ(number(f, "violated samples of normal_force:l_sole"), "30 (first at t = 0.71 s)");
  EXPECT_EQ(number(f, "violated samples of com_support"), "41 (first at t = 0.6 s)");
  EXPECT_EQ(number(f, "violated samples of base_height"), "20 (first at t = 0.81 s)");
  // The CoM ends 0.151 − 0.1 m past the polygon's edge.
  EXPECT_EQ(number(f, "CoM closest to the support polygon's edge"), "-0.051 m OUTSIDE (t = 1 s)");
  EXPECT_EQ(number(f, "least normal force, r_sole"), "150 N (t = 0.01 s)");
  EXPECT_EQ(number(f, "lowest base height"), "0.351 m (t = 1 s)");
  // Said plainly: the fall, with its time; no foot lost (no result.json
  // names one) and no early end (the series covers the episode).
  const std::string verdict = number(f, "balance");
  EXPECT_THAT(verdict, HasSubstr("THE ROBOT FALLS at t = 0.81 s (base below the threshold)"));
  EXPECT_THAT(verdict, ::testing::Not(HasSubstr("LOST CONTACT")));
  EXPECT_THAT(verdict, ::testing::Not(HasSubstr("EARLY")));
  EXPECT_TRUE(f.problems.empty()) << f.problems.front();
}

TEST(BalanceFigure, MarksTheViolatedSamplesWhereTheyAreDrawn) {
  const RunData run = floating_run("balance_marks");
  ReportFigure f = balance_figure(run, run.scenario->balance);
  const cv::Mat img = testing::decode(f.figure.png());
  ASSERT_FALSE(img.empty());
  // The CoP of r_sole: its last sample (0.1005, 0.01) is past the margin, marked
  // with a cross; a sample at t = 0.5 s (0.0505, 0.01) is inside, drawn but unmarked.
  const Mapping& cop = f.figure.at(0, 0).mapping();
  EXPECT_TRUE(testing::near(img, col_of(cop, 0.1005), row_of(cop, 0.01), colors::kVermillion, 1, 30));
  EXPECT_TRUE(testing::near(img, col_of(cop, 0.0505), row_of(cop, 0.01), colors::kBlue, 1, 30));
  EXPECT_FALSE(testing::near(img, col_of(cop, 0.0505), row_of(cop, 0.01), colors::kVermillion, 2, 30));
  // The base height: marked at t = 1 s (0.351 m), not at t = 0.3 s (0.601 m).
  const Mapping& height = f.figure.at(1, 2).mapping();
  EXPECT_TRUE(testing::near(img, col_of(height, 1.0), row_of(height, 0.351), colors::kVermillion, 1, 30));
  EXPECT_TRUE(testing::near(img, col_of(height, 0.3), row_of(height, 0.601), colors::kBlue, 1, 30));
  EXPECT_FALSE(testing::near(img, col_of(height, 0.3), row_of(height, 0.601), colors::kVermillion, 2, 30));
  // The fall threshold is a line at 0.45 m across the panel (dashed: some of its pixels).
  int on_line = 0;
  for (double t = 0.05; t < 0.5; t += 0.01)
    on_line += testing::near(img, col_of(height, t), row_of(height, 0.45), colors::kVermillion, 1, 30) ? 1 : 0;
  EXPECT_GT(on_line, 15);
  // The CoM: its end (0.151, 0) is outside the polygon and marked; its start is inside the grey polygon.
  const Mapping& com = f.figure.at(0, 2).mapping();
  EXPECT_TRUE(testing::near(img, col_of(com, 0.151), row_of(com, 0.0), colors::kVermillion, 1, 30));
  EXPECT_TRUE(testing::near(img, col_of(com, -0.05), row_of(com, 0.1), Color{225, 225, 225}, 0, 10));
}

// An empty constraints.balance takes the scenario's defaults: 0.01 m
// margins, the friction cone, 10 N, and a fall threshold of half the start's
// base height (0.3005 m, never reached here), drawn where it is.
TEST(BalanceFigure, AnEmptyBalanceSectionTakesTheScenarioDefaults) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports" / "balance_defaults";
  fs::remove_all(dir);
  fs::create_directories(dir);
  testing::write_file(dir / "config.yaml", std::string(kConfig) + "constraints: {balance: {}}\n");
  Columns columns;
  columns.min_base_height = 0.3005;  // what the engine records with that threshold
  testing::write_file(dir / "best_rollout.csv", floating_csv(columns));
  const RunData run = load_run(dir);
  ASSERT_TRUE(run.scenario && run.scenario->balance);
  ReportFigure f = balance_figure(run, run.scenario->balance);
  EXPECT_EQ(number(f, "violated samples of base_height"), "0");
  EXPECT_THAT(number(f, "balance"), ::testing::Not(HasSubstr("FALLS")));
  const cv::Mat img = testing::decode(f.figure.png());
  const Mapping& height = f.figure.at(1, 2).mapping();
  int at_half = 0, at_045 = 0;
  for (double t = 0.05; t < 0.5; t += 0.01) {
    at_half += testing::near(img, col_of(height, t), row_of(height, 0.3005), colors::kVermillion, 1, 30) ? 1 : 0;
    at_045 += testing::near(img, col_of(height, t), row_of(height, 0.45), colors::kVermillion, 1, 30) ? 1 : 0;
  }
  EXPECT_GT(at_half, 15);
  EXPECT_EQ(at_045, 0);
}

TEST(BalanceFigure, WithoutBalanceLimitsNothingIsMarkedAndTheFigureSaysSo) {
  Columns columns;
  columns.g = false;  // the engine records no g_ columns without constraints.balance
  const RunData run = floating_run("balance_no_limits", columns, false);
  ASSERT_FALSE(run.scenario->balance.has_value());
  ReportFigure f = balance_figure(run, std::nullopt);
  for (const auto& [what, value] : f.numbers) EXPECT_THAT(what, ::testing::Not(HasSubstr("violated samples")));
  ASSERT_FALSE(f.problems.empty());
  EXPECT_THAT(f.problems.front(), HasSubstr("no constraints.balance"));
  EXPECT_THAT(number(f, "balance"), ::testing::Not(HasSubstr("FALLS")));
  const cv::Mat img = testing::decode(f.figure.png());
  const Mapping& cop = f.figure.at(0, 0).mapping();
  EXPECT_FALSE(testing::near(img, col_of(cop, 0.1005), row_of(cop, 0.01), colors::kVermillion, 2, 30));
}

TEST(BalanceFigure, MissingComAndSoleColumnsLeaveTheirPanelsWithAMessage) {
  const RunData run = floating_run("balance_no_com", {false, false});
  ASSERT_TRUE(balance_figure_applies(run));
  ReportFigure f = balance_figure(run, run.scenario->balance);
  EXPECT_FALSE(f.figure.png().empty());
  ASSERT_FALSE(f.problems.empty());
  EXPECT_THAT(f.problems.front(), HasSubstr("no com_x/com_y columns"));
  EXPECT_THAT(f.problems.front(), HasSubstr("no sole_x/sole_y/sole_yaw columns"));
  EXPECT_FALSE(f.figure.at(0, 2).has_data());
  EXPECT_THAT(number(f, "CoM closest to the support polygon's edge"), HasSubstr("no number"));
  // The recorded constraint values are still counted.
  EXPECT_EQ(number(f, "violated samples of cop_x:r_sole"), "11 (first at t = 0.9 s)");
  EXPECT_EQ(number(f, "violated samples of com_support"), "41 (first at t = 0.6 s)");
  // Through the whole report too.
  const auto files = write_report(run.dir);
  EXPECT_TRUE(std::any_of(files.begin(), files.end(), [](const fs::path& p) { return p.filename() == "balance.png"; }));
}

// Without a result.json there is no best_status: a series that stops before
// the episode's end says only that it ended early.
TEST(BalanceFigure, ASeriesThatEndsEarlyWithoutAResultSaysItEndedEarly) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports" / "balance_early";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string config = kConfig;
  config.replace(config.find("duration: 1"), 11, "duration: 3");
  testing::write_file(dir / "config.yaml", config);
  testing::write_file(dir / "best_rollout.csv", floating_csv({}));
  const RunData run = load_run(dir);
  const ReportFigure f = balance_figure(run, std::nullopt);
  EXPECT_THAT(number(f, "balance"), HasSubstr("THE ROLLOUT ENDED EARLY at t ≈ 1 s of 3 s"));
}

// The foot that lost contact is the one result.json's best_status names
// (the rollout's own words), at its time, though the series shows another
// foot unloaded (l_sole's normal force is 0 from t = 0.76 s); another
// divergence is said as such, and "" (the whole episode) is no divergence.
TEST(BalanceFigure, TheLostFootIsTheOneBestStatusNames) {
  const RunData lost = floating_run("balance_lost_foot", {}, true,
                                    "diverged at t = 0.206 s: foot 'r_sole' lost contact with the ground (the robot falls)");
  ASSERT_TRUE(lost.result && lost.result->best_status) << lost.result_error;
  const ReportFigure f = balance_figure(lost, lost.scenario->balance);
  EXPECT_THAT(number(f, "balance"), HasSubstr("FOOT r_sole LOST CONTACT at t = 0.206 s"));
  EXPECT_THAT(number(f, "balance"), ::testing::Not(HasSubstr("l_sole")));
  EXPECT_THAT(number(f, "balance"), HasSubstr("THE ROBOT FALLS at t = 0.81 s"));
  const RunData nan = floating_run("balance_nonfinite", {}, true, "diverged at t = 0.500 s: non-finite state");
  const std::string said = number(balance_figure(nan, nan.scenario->balance), "balance");
  EXPECT_THAT(said, HasSubstr("THE ROLLOUT DIVERGED at t = 0.500 s (result.json best_status: diverged at t = 0.500 s: "
                              "non-finite state)"));
  EXPECT_THAT(said, ::testing::Not(HasSubstr("LOST CONTACT")));
  const RunData whole = floating_run("balance_whole", {}, true, "");
  const std::string kept = number(balance_figure(whole, whole.scenario->balance), "balance");
  EXPECT_THAT(kept, ::testing::Not(HasSubstr("DIVERGED")));
  EXPECT_THAT(kept, ::testing::Not(HasSubstr("LOST")));
}

// The disturbance's force (push_ columns): a shaded span over the time
// panels while it acts, t ∈ [0.2, 0.3) s, and its size in the numbers.
TEST(BalanceFigure, APushIsShadedWhileItActs) {
  Columns columns;
  columns.push = true;
  const RunData run = floating_run("balance_push", columns);
  ReportFigure f = balance_figure(run, run.scenario->balance);
  EXPECT_EQ(number(f, "push from t = 0.2 s to t = 0.3 s"), "20.62 N at most: (20, -5, 0) N, world");
  const cv::Mat img = testing::decode(f.figure.png());
  const Color shade{255, 228, 170};
  // The base height panel (0.601 m until 0.5 s): below the trace, inside the span and outside it.
  const Mapping& height = f.figure.at(1, 2).mapping();
  EXPECT_TRUE(testing::near(img, col_of(height, 0.25), row_of(height, 0.2), shade, 0, 12));
  EXPECT_FALSE(testing::near(img, col_of(height, 0.15), row_of(height, 0.2), shade, 1, 12));
  EXPECT_FALSE(testing::near(img, col_of(height, 0.35), row_of(height, 0.2), shade, 1, 12));
  // The forces of r_sole (150 N): below them, in the span.
  const Mapping& forces = f.figure.at(1, 0).mapping();
  EXPECT_TRUE(testing::near(img, col_of(forces, 0.25), row_of(forces, 100.0), shade, 0, 12));
  EXPECT_FALSE(testing::near(img, col_of(forces, 0.6), row_of(forces, 100.0), shade, 1, 12));
  // Without the columns, or with a zero force, nothing is shaded.
  const RunData plain = floating_run("balance_no_push");
  ReportFigure g = balance_figure(plain, plain.scenario->balance);
  const cv::Mat none = testing::decode(g.figure.png());
  EXPECT_FALSE(testing::near(none, col_of(g.figure.at(1, 2).mapping(), 0.25), row_of(g.figure.at(1, 2).mapping(), 0.2), shade, 1, 12));
  for (const auto& [what, value] : g.numbers) EXPECT_THAT(what, ::testing::Not(HasSubstr("push")));
}

TEST(BalanceFigure, AFixedBaseRunHasNoBalanceFigure) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports" / "balance_fixed";
  fs::remove_all(dir);
  testing::write_run_dir(dir);
  const RunData run = load_run(dir);
  EXPECT_FALSE(balance_figure_applies(run));
  for (const auto& f : run_figures(run)) EXPECT_NE(f.file, "balance.png");
  // Asked for anyway: a figure that says why it is empty.
  ReportFigure empty = balance_figure(run, std::nullopt);
  ASSERT_EQ(empty.problems.size(), 1u);
  EXPECT_THAT(empty.problems.front(), HasSubstr("not a floating-base rollout"));
  EXPECT_FALSE(empty.figure.png().empty());
  const RunData floating = floating_run("balance_listed");
  const auto figures = run_figures(floating);
  EXPECT_TRUE(std::any_of(figures.begin(), figures.end(), [](const ReportFigure& f) { return f.file == "balance.png"; }));
}

// Past a corner of the support polygon the CoM's distance is to the corner:
// soles yawed by 90° (0.1 × 0.2 m in the world) at (0, ±0.1) make the
// polygon x ∈ [−0.05, 0.05], y ∈ [−0.2, 0.2]; the CoM ends at (0.151, 0.001)
// inside in y, so 0.101 m beyond the edge x = 0.05 … and, moved to y = 0.3,
// (0.101² + 0.1²)^½ = 0.1421 m from the corner (0.05, 0.2).
TEST(BalanceFigure, TheCoMsDistanceOutsideThePolygonIsEuclidean) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports" / "balance_corner";
  fs::remove_all(dir);
  fs::create_directories(dir);
  testing::write_file(dir / "config.yaml", std::string(kConfig) + kBalance);
  Columns geometry;
  geometry.g = false;  // the distance is the figure's own number, not a recorded g
  std::string csv = floating_csv(geometry);
  auto replace_all = [&](const std::string& from, const std::string& to) {
    for (std::size_t at = csv.find(from); at != std::string::npos; at = csv.find(from, at + to.size())) csv.replace(at, from.size(), to);
  };
  replace_all(",0,-0.1,0,0,0.1,0\n", ",0,-0.1,1.5707963267948966,0,0.1,1.5707963267948966\n");
  testing::write_file(dir / "best_rollout.csv", csv);
  const ReportFigure edge = balance_figure(load_run(dir), std::nullopt);
  EXPECT_EQ(number(edge, "CoM closest to the support polygon's edge"), "-0.101 m OUTSIDE (t = 1 s)");
  replace_all(",0,0.5,", ",0.3,0.5,");  // com_y = 0.3 in every row
  testing::write_file(dir / "best_rollout.csv", csv);
  const ReportFigure corner = balance_figure(load_run(dir), std::nullopt);
  EXPECT_EQ(number(corner, "CoM closest to the support polygon's edge"), "-0.1421 m OUTSIDE (t = 1 s)");
}

TEST(BalanceFigure, ConfigYamlContactsAndBalanceAreRead) {
  const RunData run = floating_run("balance_config");
  ASSERT_TRUE(run.scenario);
  const ScenarioInfo& s = *run.scenario;
  EXPECT_TRUE(s.floating_base);
  EXPECT_DOUBLE_EQ(s.duration_s, 1.0);
  ASSERT_TRUE(s.contacts);
  EXPECT_DOUBLE_EQ(s.contacts->friction, 0.5);
  ASSERT_EQ(s.contacts->feet.size(), 2u);
  EXPECT_EQ(s.contacts->feet[1].frame, "l_sole");
  EXPECT_DOUBLE_EQ(s.contacts->feet[1].size_m.y(), 0.1);
  ASSERT_TRUE(s.balance);
  EXPECT_TRUE(s.balance->friction_cone);
  EXPECT_DOUBLE_EQ(*s.balance->min_base_height_m, 0.45);
  // `balance: true` takes every default, `false` none.
  const ScenarioInfo on = parse_scenario_info("constraints: {balance: true}\n", "c.yaml", ".");
  ASSERT_TRUE(on.balance);
  EXPECT_DOUBLE_EQ(*on.balance->cop_margin_m, 0.01);
  EXPECT_TRUE(on.balance->friction_cone);
  EXPECT_DOUBLE_EQ(*on.balance->min_normal_force_N, 10.0);
  EXPECT_DOUBLE_EQ(*on.balance->com_margin_m, 0.01);
  EXPECT_FALSE(on.balance->min_base_height_m);  // half the start's height, resolved from the series
  EXPECT_FALSE(parse_scenario_info("constraints: {balance: false}\n", "c.yaml", ".").balance);
  // A bad value names the key.
  EXPECT_THROW(
      {
        try {
          parse_scenario_info("contacts: {feet: [{frame: a, size: [1, 2]}]}\n", "c.yaml", ".");
        } catch (const InputError& e) {
          EXPECT_THAT(e.what(), HasSubstr("c.yaml: contacts.feet[0]"));
          throw;
        }
      },
      InputError);
}

}  // namespace
}  // namespace safeprio::reports
