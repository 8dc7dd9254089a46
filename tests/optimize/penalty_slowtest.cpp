// Success rates of the penalized CMA-ES variants under the paper's protocol
// (feasible start, exploration 0.1, 5000 evaluations, 40 seeds). Reported, and
// bounded below only where the method is expected to work.
#include "optimize/optimizer_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace safeprio::optimize {
namespace {

TEST(PenaltyVariantsStudy, SuccessRatesUnderThePapersProtocol) {
  for (const std::string algo : {"cmaes-vanilla", "cmaes-adaptive"}) {
    for (const std::string problem : {"TR2", "g07", "g09", "HB"}) {
      for (const double tol : {1e-6, 1e-3}) {
        const testing::Study st = testing::study(algo, problem, 40, 5000, tol, 5000, false);
        std::printf("  %-14s %-4s tol %.0e: success %2d/40, median evaluations %5.0f\n", algo.c_str(),
                    problem.c_str(), tol, st.successes, st.median_objective_evaluations);
        EXPECT_EQ(st.outside_box_runs, 0);
        if (problem == "TR2" && tol == 1e-3) {
          EXPECT_GE(st.successes, 38) << algo;
        }
      }
    }
  }
}

}  // namespace
}  // namespace safeprio::optimize
