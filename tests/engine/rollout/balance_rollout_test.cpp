// The balance constraints of a standing rollout (constraints.balance): at
// rest every one holds and each value is the hand-computed one (the CoM's
// distance to the edge of the rectangle the two parallel soles span, the
// measured wrench's CoP against the sole's edge), and a push on the base
// (SimWorld::apply_external_force) that the controller rejects keeps them
// all, while a large one breaks the CoP constraint, reported by name.
#include "safeprio/engine/rollout/rollout.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "engine/scenario_support.hpp"
#include "engine/standing_scenario.hpp"

namespace safeprio::engine {
namespace {

using testing::standing_text;

constexpr double kHalfLength = 0.1989 / 2, kHalfWidth = 0.098 / 2;

int index_of(const ScenarioModel& model, const std::string& name) {
  const auto& names = model.constraint_names();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw std::out_of_range("no constraint " + name);
  return static_cast<int>(it - names.begin());
}

// The standing model with every task holding the start (hand and CoM where
// they are after seating, the posture at q0) and the given balance block.
ScenarioModel at_rest_model(const std::string& duration_s, const std::string& balance, double com_kp = 10.0) {
  Eigen::Vector3d hand, com;
  testing::start_of(hand, com);
  return ScenarioModel(testing::parse_text(standing_text(10, hand, com, duration_s, ", balance: " + balance, com_kp)));
}

const Eigen::Vector3d kHold(0.0, 1.0, 1.0);  // α: CoM and posture on, the hand off

TEST(BalanceRollout, AtRestEveryValueIsTheHandComputedOne) {
  const ScenarioModel model =
      at_rest_model("0.001", "{cop_margin: 0.01, min_normal_force: 10, com_margin: 0.01, min_base_height: 0.45}");
  const std::vector<std::string> expected = {
      "cop_x:r_sole_contact", "cop_y:r_sole_contact", "friction:r_sole_contact", "normal_force:r_sole_contact",
      "cop_x:l_sole_contact", "cop_y:l_sole_contact", "friction:l_sole_contact", "normal_force:l_sole_contact",
      "com_support",          "base_height"};
  const ConstraintLayout& layout = model.constraints();
  ASSERT_EQ(layout.balance_count(), 10);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(model.constraint_names()[static_cast<std::size_t>(layout.first_balance() + i)], expected[static_cast<std::size_t>(i)]);
    EXPECT_EQ(layout.families()[static_cast<std::size_t>(layout.first_balance() + i)], "balance");
  }
  // One step: one sample, the state x_0 (recorded in row 0) and the wrench of step 0.
  Rollout rollout(model);
  RolloutOptions options;
  options.record_stride = 1;
  const RolloutResult r = rollout.run_fixed_alpha(kHold, options);
  ASSERT_FALSE(r.diverged) << r.status;
  ASSERT_EQ(r.series.rows(), 1u);
  const TimeSeries& s = r.series;
  auto at = [&](const std::string& column) { return s.at(0, s.column(column)); };
  // The soles at q = 0 are parallel, along world x, side by side, the right
  // one 0.1 mm ahead (+x) of the left one: their corners span a hexagon
  // with the outer long edges y = y_l − h_y and y = y_r + h_y, the right
  // sole's front edge x = x_r + h_x, the left sole's back edge x = x_l − h_x,
  // and two short slanted edges joining the soles' inner-front and
  // inner-back corners to the other sole's. (The sole frames' x axes point
  // along world −x: yaw π, root_link axes; world y to the robot's right.)
  ASSERT_NEAR(std::sin(at("sole_yaw_r_sole_contact")), 0.0, 1e-9);
  ASSERT_NEAR(std::sin(at("sole_yaw_l_sole_contact")), 0.0, 1e-9);
  const double xl = at("sole_x_l_sole_contact"), yl = at("sole_y_l_sole_contact");
  const double xr = at("sole_x_r_sole_contact"), yr = at("sole_y_r_sole_contact");
  ASSERT_LT(yl, yr);
  ASSERT_GT(xr, xl);
  const double cx = at("com_x"), cy = at("com_y");
  // Distance of (cx, cy) to the line through (x1, y1) and (x2, y2).
  auto to_line = [&](double x1, double y1, double x2, double y2) {
    return std::abs((x2 - x1) * (y1 - cy) - (x1 - cx) * (y2 - y1)) / std::hypot(x2 - x1, y2 - y1);
  };
  const double hx = kHalfLength, hy = kHalfWidth;
  const double to_edge = std::min({cy - (yl - hy), (yr + hy) - cy, (xr + hx) - cx, cx - (xl - hx),
                                   to_line(xl + hx, yl - hy, xr + hx, yr - hy), to_line(xl - hx, yl + hy, xr - hx, yr + hy)});
  EXPECT_GT(to_edge, 0.04);  // well inside: the CoM above the middle of the feet
  EXPECT_NEAR(r.constraints[static_cast<std::size_t>(index_of(model, "com_support"))], 0.01 - to_edge, 1e-6);
  EXPECT_NEAR(r.constraints[static_cast<std::size_t>(index_of(model, "base_height"))], 0.45 - at("base_z"), 1e-12);
  // The feet: the world's wrenches after the run are those of step 0.
  for (int f = 0; f < 2; ++f) {
    const std::string frame = f == 0 ? "r_sole_contact" : "l_sole_contact";
    const ContactWrench& w = rollout.world().foot_wrench(f);
    ASSERT_GT(w.points, 0);
    auto g = [&](const std::string& name) { return r.constraints[static_cast<std::size_t>(index_of(model, name + ":" + frame))]; };
    EXPECT_EQ(g("cop_x"), std::abs(w.cop_m.x()) - (kHalfLength - 0.01));
    EXPECT_EQ(g("cop_y"), std::abs(w.cop_m.y()) - (kHalfWidth - 0.01));
    EXPECT_EQ(g("friction"), w.tangential_N - 1.0 * w.normal_N);
    EXPECT_EQ(g("normal_force"), 10.0 - w.normal_N);
  }
  EXPECT_TRUE(r.feasible());
}

TEST(BalanceRollout, TheDefaultBaseHeightThresholdIsHalfTheStartHeight) {
  const ScenarioModel model = at_rest_model("0.001", "true");
  Rollout rollout(model);
  RolloutOptions options;
  options.record_stride = 1;
  const RolloutResult r = rollout.run_fixed_alpha(kHold, options);
  const double z0 = r.series.at(0, r.series.column("base_z"));
  EXPECT_NEAR(r.constraints[static_cast<std::size_t>(index_of(model, "base_height"))], -0.5 * z0, 1e-12);
  EXPECT_EQ(model.constraints().balance_count(), 10);  // every default on, the friction cone too
}

TEST(BalanceRollout, StandingStillForOneSecondKeepsEveryBalanceConstraint) {
  const ScenarioModel model =
      at_rest_model("1", "{cop_margin: 0.01, min_normal_force: 10, com_margin: 0.01, min_base_height: 0.45}");
  Rollout rollout(model);
  RolloutOptions options;
  options.margins = true;  // the largest value of every constraint over the samples
  const RolloutResult r = rollout.run_fixed_alpha(kHold, options);
  ASSERT_FALSE(r.diverged) << r.status;
  const int first = model.constraints().first_balance();
  for (int i = first; i < model.constraint_count(); ++i)
    EXPECT_LT(r.constraints[static_cast<std::size_t>(i)], 0.0) << model.constraint_names()[static_cast<std::size_t>(i)];
}

struct Push {
  double force_N = 0.0;  // along world x, on the root link at its origin
  double start_s = 0.2, duration_s = 0.1;
};

// A standing rollout holding the start, pushed on the base.
RolloutResult pushed(const ScenarioModel& model, const Push& push, RolloutOptions options) {
  Rollout rollout(model);
  std::function<void(SimWorld&)> on_state = [&](SimWorld& world) {
    // The state after a step at t: the force acts during the next step.
    const double t = world.time_s();
    if (t >= push.start_s - 1e-9 && t < push.start_s + push.duration_s - 1e-9)
      world.apply_external_force(-1, Eigen::Vector3d(push.force_N, 0.0, 0.0), world.base().pose.translation_m);
  };
  options.on_state = &on_state;
  return rollout.run_fixed_alpha(kHold, options);
}

RolloutOptions margins_recorded() {
  RolloutOptions options;
  options.margins = true;  // the largest value of every constraint over the samples
  options.record_stride = 10;
  return options;
}

std::vector<std::string> violated_names(const ScenarioModel& model, const RolloutResult& r) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < r.constraints.size(); ++i)
    if (!(r.constraints[i] <= 0.0)) out.push_back(model.constraint_names()[i]);
  return out;
}

const char* const kBalance = "{cop_margin: 0.01, min_normal_force: 10, com_margin: 0.01, min_base_height: 0.45}";

// 10 N for 0.1 s on the pelvis (1 N s): the CoM and posture tasks bring the
// base back (it moves 17 mm and ends 0.13 mm from its start) and no
// constraint is violated at any sample.
TEST(BalanceRollout, ASmallPushIsRejected) {
  const ScenarioModel model = at_rest_model("3", kBalance);
  const RolloutResult r = pushed(model, Push{10.0}, margins_recorded());
  ASSERT_FALSE(r.diverged) << r.status;
  EXPECT_TRUE(violated_names(model, r).empty()) << ::testing::PrintToString(violated_names(model, r));
  const TimeSeries& s = r.series;
  auto offset = [&](std::size_t row) {
    return std::hypot(s.at(row, s.column("base_x")) - s.at(0, s.column("base_x")),
                      s.at(row, s.column("base_y")) - s.at(0, s.column("base_y")));
  };
  double largest = 0.0;
  for (std::size_t row = 0; row < s.rows(); ++row) largest = std::max(largest, offset(row));
  EXPECT_GT(largest, 0.01);              // the push moved the base
  EXPECT_LT(offset(s.rows() - 1), 1e-3);  // and it came back within 1 mm
}

// Pushes of 12-50 N for 0.1 s tilt the soles by nanometres: a sole whose four
// corners all rose above the ground (by 1-9 nm, 160 N on it) used to lose
// every contact point for a step, because Bullet freed its manifold with
// its bounding box's overlap (docs/ENGINE.md "Why a pushed sole lost its
// contact"). The ground's bounding box now reaches a contact breaking
// threshold above it: each push is rejected, both soles stay loaded (the
// least normal force at any step above 100 N) and the base returns.
TEST(BalanceRollout, PushesThatTiltTheSolesByNanometresAreRejected) {
  const ScenarioModel model = at_rest_model("1.5", std::string(kBalance) + ", sample_stride: 1");
  for (const double force : {12.0, 20.0, -15.0, -50.0}) {
    const RolloutResult r = pushed(model, Push{force}, margins_recorded());
    ASSERT_FALSE(r.diverged) << force << " N: " << r.status;
    for (const char* foot : {"r_sole_contact", "l_sole_contact"})
      EXPECT_LT(r.constraints[static_cast<std::size_t>(index_of(model, std::string("normal_force:") + foot))], 10.0 - 100.0)
          << force << " N, " << foot;
    EXPECT_LT(r.constraints[static_cast<std::size_t>(index_of(model, "base_height"))], 0.0) << force << " N";
  }
}

// The scenario's `disturbances` apply the same push as the test hook, bit for
// bit (the force at the root link's origin during the steps from
// t = 0.2 s to 0.3 s).
TEST(BalanceRollout, TheDisturbancesKeyPushesAsTheHookDoes) {
  Eigen::Vector3d hand, com;
  testing::start_of(hand, com);
  const std::string text = standing_text(10, hand, com, "1", std::string(", balance: ") + kBalance);
  const ScenarioModel model(testing::parse_text(text));
  const ScenarioModel keyed(testing::parse_text(
      text + "disturbances: [{link: root_link, force: [10, 0, 0], start: 0.2, duration: 0.1}]\n"));
  const RolloutResult hooked = pushed(model, Push{10.0}, margins_recorded());
  Rollout rollout(keyed);
  const RolloutResult by_key = rollout.run_fixed_alpha(kHold, margins_recorded());
  ASSERT_FALSE(by_key.diverged) << by_key.status;
  EXPECT_EQ(by_key.constraints, hooked.constraints);
  EXPECT_EQ(by_key.fitness, hooked.fitness);
  // The series are the same doubles but for the push_ columns: the key's
  // push is recorded (10 N along x in the rows t = 0.2 … 0.29 s, whose steps
  // it acts on), the test hook's is not.
  const TimeSeries& a = by_key.series;
  const TimeSeries& b = hooked.series;
  ASSERT_EQ(a.columns, b.columns);
  ASSERT_EQ(a.rows(), b.rows());
  const std::size_t fx = a.column("push_fx");
  ASSERT_EQ(a.column("push_fy"), fx + 1);
  ASSERT_EQ(a.column("push_fz"), fx + 2);
  int pushed_rows = 0;
  for (std::size_t row = 0; row < a.rows(); ++row) {
    for (std::size_t c = 0; c < a.columns.size(); ++c) {
      if (c >= fx && c < fx + 3) continue;
      ASSERT_EQ(a.at(row, c), b.at(row, c)) << a.columns[c] << " row " << row;
    }
    const double t = a.at(row, a.column("t"));
    const bool on = t >= 0.2 - 1e-9 && t < 0.3 - 1e-9;
    EXPECT_EQ(a.at(row, fx), on ? 10.0 : 0.0) << "t = " << t;
    EXPECT_EQ(a.at(row, fx + 1), 0.0);
    EXPECT_EQ(a.at(row, fx + 2), 0.0);
    EXPECT_EQ(b.at(row, fx), 0.0);
    pushed_rows += on ? 1 : 0;
  }
  EXPECT_EQ(pushed_rows, 10);
  const RolloutResult still = Rollout(model).run_fixed_alpha(kHold, margins_recorded());
  EXPECT_NE(by_key.series.values, still.series.values);  // it did push
  // A link the robot does not have is refused, with its line.
  EXPECT_THAT(testing::error_of([&] {
                ScenarioModel{testing::parse_text(text + "disturbances: [{link: nose, force: [1, 0, 0], start: 0, duration: 1}]\n",
                                                  "bad.yaml")};
              }),
              ::testing::AllOf(::testing::HasSubstr("bad.yaml:"), ::testing::HasSubstr("disturbances[0].link"),
                               ::testing::HasSubstr("unknown link 'nose'")));
}

// 300 N for 0.1 s: a sole loses its contact points within a few steps and
// the robot falls. Sampled at every step and stopped at the first
// violation, the rollout names the balance constraints the lost foot broke
// (its CoP, undefined without contact, and its normal force); run to the
// end it is a diverged rollout whose status names the foot.
TEST(BalanceRollout, ALargePushBreaksTheCopConstraintAndSaysWhich) {
  const ScenarioModel model = at_rest_model("1", std::string(kBalance) + ", sample_stride: 1");
  const RolloutResult fell = pushed(model, Push{300.0}, margins_recorded());
  EXPECT_TRUE(fell.diverged);
  EXPECT_NE(fell.status.find("lost contact"), std::string::npos) << fell.status;
  EXPECT_FALSE(fell.feasible());

  RolloutOptions options;
  options.stop_at_first_violation = true;
  const RolloutResult r = pushed(model, Push{300.0}, options);
  ASSERT_FALSE(r.diverged) << r.status;
  EXPECT_NE(r.status.find("stopped at first violation"), std::string::npos) << r.status;
  EXPECT_GT(r.steps, 200);  // not before the push
  const std::vector<std::string> violated = violated_names(model, r);
  EXPECT_NE(std::find(violated.begin(), violated.end(), "cop_x:r_sole_contact"), violated.end())
      << ::testing::PrintToString(violated);
  for (const auto& name : violated)
    EXPECT_EQ(model.constraints().families()[static_cast<std::size_t>(index_of(model, name))], "balance") << name;
}

// The series records the balance values the rollout computed (g_NAME, one
// per balance constraint, in the layout's order). Read back: at the
// samples they are the values it aggregated (their max with margins, their
// sum of max(0, g) with the integral, bit for bit), a row between samples
// has its own state's values, and a row's wrench is the one of the step
// from it (the next row's fn_ column).
TEST(BalanceRollout, TheRecordedBalanceColumnsAreTheValuesTheRolloutAggregates) {
  // Limits the steady state breaks (each sole carries ~160 N < 200 N) and keeps.
  const ScenarioModel model = at_rest_model(
      "0.5", "{cop_margin: 0.01, min_normal_force: 200, com_margin: 0.01, min_base_height: 0.45}, aggregation: integral");
  const ConstraintLayout& layout = model.constraints();
  const int first = layout.first_balance();
  std::vector<std::size_t> columns;
  auto run = [&](RolloutOptions options, std::vector<std::size_t>& out) {
    Rollout rollout(model);
    RolloutResult r = rollout.run_fixed_alpha(kHold, options);
    out.clear();
    for (int i = first; i < layout.size(); ++i)
      out.push_back(r.series.column("g_" + layout.names()[static_cast<std::size_t>(i)]));
    return r;
  };
  RolloutOptions every_sample;
  every_sample.record_stride = 10;  // the sample stride: every row a sample
  const RolloutResult integral = run(every_sample, columns);
  ASSERT_FALSE(integral.diverged) << integral.status;
  ASSERT_EQ(columns.size(), 10u);
  // Right after the sole columns, in the layout's order.
  EXPECT_EQ(integral.series.columns[columns[0] - 1], "sole_yaw_l_sole_contact");
  for (std::size_t j = 1; j < columns.size(); ++j) EXPECT_EQ(columns[j], columns[0] + j);
  ASSERT_EQ(integral.series.rows(), 50u);
  bool some_violated = false;
  for (std::size_t j = 0; j < columns.size(); ++j) {
    double sum = 0.0;
    for (std::size_t row = 0; row < integral.series.rows(); ++row) sum += std::max(0.0, integral.series.at(row, columns[j]));
    EXPECT_EQ(sum, integral.constraints[static_cast<std::size_t>(first) + j]) << layout.names()[static_cast<std::size_t>(first) + j];
    some_violated = some_violated || sum > 0.0;
  }
  EXPECT_TRUE(some_violated);  // normal_force: 200 N is more than a sole carries
  RolloutOptions margins = every_sample;
  margins.margins = true;
  const RolloutResult max = run(margins, columns);
  for (std::size_t j = 0; j < columns.size(); ++j) {
    double largest = -std::numeric_limits<double>::infinity();
    for (std::size_t row = 0; row < max.series.rows(); ++row) largest = std::max(largest, max.series.at(row, columns[j]));
    EXPECT_EQ(largest, max.constraints[static_cast<std::size_t>(first) + j]) << layout.names()[static_cast<std::size_t>(first) + j];
  }
  // Every step recorded: the samples' rows are the same doubles, and every row has finite values.
  RolloutOptions every_step;
  every_step.record_stride = 1;
  const RolloutResult all = run(every_step, columns);
  ASSERT_EQ(all.series.rows(), 500u);
  EXPECT_EQ(all.constraints, integral.constraints);  // recording changes nothing
  const std::size_t fn_r = all.series.column("fn_r_sole_contact"), base_z = all.series.column("base_z");
  const std::size_t normal_r = all.series.column("g_normal_force:r_sole_contact");
  const std::size_t height = all.series.column("g_base_height");
  for (std::size_t row = 0; row < all.series.rows(); ++row) {
    for (std::size_t j = 0; j < columns.size(); ++j) {
      ASSERT_TRUE(std::isfinite(all.series.at(row, columns[j]))) << "row " << row;
      if (row % 10 == 0) {
        EXPECT_EQ(all.series.at(row, columns[j]), integral.series.at(row / 10, columns[j])) << row;
      }
    }
    // The state's own base height (ground at 0) and the next row's wrench.
    EXPECT_EQ(all.series.at(row, height), 0.45 - all.series.at(row, base_z)) << "row " << row;
    if (row + 1 < all.series.rows()) {
      EXPECT_EQ(all.series.at(row, normal_r), 200.0 - all.series.at(row + 1, fn_r)) << "row " << row;
    }
  }
  // A fixed-base series and a floating one without balance constraints have no g_ columns.
  const ScenarioModel plain = at_rest_model("0.01", "false");
  Rollout rollout(plain);
  const RolloutResult r = rollout.run_fixed_alpha(kHold, every_step);
  for (const auto& c : r.series.columns) EXPECT_NE(c.rfind("g_", 0), 0u) << c;
}

// The reader refuses robustness with a floating base; a Perturbation built
// in code meets the worker's guard (Perturbation::nominal()).
TEST(BalanceRollout, AFloatingWorkerRefusesAPerturbedRobot) {
  const ScenarioModel model = at_rest_model("0.01", "true");
  Perturbation p;
  EXPECT_TRUE(p.nominal());
  EXPECT_NO_THROW(Rollout(model, p));
  p.torque_noise_Nm = 0.5;
  EXPECT_FALSE(p.nominal());
  EXPECT_THROW(Rollout(model, p), ScenarioError);
  p = Perturbation{};
  p.q0_offset_rad = Eigen::VectorXd::Zero(model.dof());
  EXPECT_FALSE(p.nominal());
  EXPECT_THROW(Rollout(model, p), ScenarioError);
  // A Scenario built in code with balance on a fixed base is refused by the model.
  Scenario fixed = model.scenario();
  fixed.robot.base_type = BaseType::kFixed;
  fixed.contacts = ContactSpec{};
  EXPECT_THAT(testing::error_of([&] { ScenarioModel{fixed}; }), ::testing::HasSubstr("constraints.balance"));
}

}  // namespace
}  // namespace safeprio::engine
