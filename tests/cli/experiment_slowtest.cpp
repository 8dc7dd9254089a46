// The README's main job, at budget 300 instead of its 500: the (1+1)-CMA-ES with
// covariance constrained adaptation improves RB1 from its feasible start and
// ends with zero violations.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace {

namespace fs = std::filesystem;

TEST(OptimizeRb1, Cmaes11ConstrainedBudget300ImprovesWithZeroViolations) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "rb1_cmaes11_300";
  fs::remove_all(dir);
  const std::string command = std::string(SAFEPRIO_EXE) + " optimize " SAFEPRIO_SOURCE_DIR
                              "/assets/scenarios/rb1.yaml --algo cmaes11-constrained --budget 300 --seed 1 "
                              "--threads 2 --quiet --no-report --out " + dir.string();
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const auto result = nlohmann::json::parse(std::ifstream(dir / "result.json"));
  const double start = result["start_fitness"], best = result["best_fitness"];
  RecordProperty("start_fitness", std::to_string(start));
  RecordProperty("best_fitness", std::to_string(best));
  EXPECT_GT(best, start);
  EXPECT_EQ(result["violations"], 0);
  EXPECT_EQ(result["n_constraints"], 32);
  EXPECT_EQ(result["evaluations"], 300);
}

}  // namespace
