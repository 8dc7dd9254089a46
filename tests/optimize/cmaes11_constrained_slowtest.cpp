// The acceptance study for cmaes11-constrained: 40 seeded runs on each
// of the eight analytic problems from the feasible start.
#include "optimize/optimizer_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>

namespace safeprio::optimize {
namespace {

TEST(Cmaes11ConstrainedStudy, FortySeedsOnEveryAnalyticProblem) {
  // Median objective evaluations of an independent sketch of the method
  // (docs/PAPER.md §4.10; 21 runs each, target 1e-8·max(1,|f*|), stricter than ours).
  const std::map<std::string, double> reference = {{"TR2", 412},  {"g06", 307},  {"g07", 1984}, {"g09", 1274},
                                                   {"g10", 3662}, {"HB", 943},   {"2.40", 1237}, {"2.41", 1158}};
  for (const std::string& name : analytic_problem_names()) {
    const testing::Study st = testing::study("cmaes11-constrained", name, 40, 40000, 1e-6, 20000, true);
    // Also to the reference's own target, for a like-for-like comparison (reported, not asserted).
    const testing::Study strict = testing::study("cmaes11-constrained", name, 40, 40000, 1e-8, 20000, false);
    std::printf("  %-5s successes %2d/40  median objective evaluations %5.0f;  to 1e-8: %2d/40, median %5.0f"
                "  (reference %4.0f)\n",
                name.c_str(), st.successes, st.median_objective_evaluations, strict.successes,
                strict.median_objective_evaluations, reference.at(name));
    EXPECT_GE(st.successes, 38) << name;
    EXPECT_EQ(st.parent_infeasible_runs, 0) << name;
    EXPECT_EQ(st.outside_box_runs, 0) << name;
    // 10 % slack: the median of 21 reference runs is itself uncertain by about that much.
    EXPECT_LE(st.median_objective_evaluations, 1.1 * reference.at(name)) << name;
  }
}

}  // namespace
}  // namespace safeprio::optimize
