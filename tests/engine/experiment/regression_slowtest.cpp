// The whole regression suite as CI runs it (ci/regression.sh): every bundled
// baseline replayed and re-optimized with its stored budget and seed.
#include "engine/regression_support.hpp"

#include <gtest/gtest.h>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;

TEST(RegressCli, BundledBaselinesPassWithOptimization) {
  const fs::path out = testing::fresh_dir("slow_bundled");
  std::string args = "regress";
  int optimization_baselines = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(SAFEPRIO_SOURCE_DIR) / "assets" / "baselines")) {
    if (entry.path().extension() != ".json") continue;
    args.append(" ").append(entry.path().string());  // not a + b: GCC 12 warns falsely (-Wrestrict)
    optimization_baselines += testing::read_json(entry.path())["kind"] == "optimization" ? 1 : 0;
  }
  const testing::CommandRun r = testing::run_safeprio(args + " --threads 2 --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json summary = testing::read_json(out / "regression.json");
  EXPECT_EQ(summary["passed"], true) << r.output;
  int optimization_checks = 0;
  for (const auto& b : summary["baselines"])
    for (const auto& c : b["checks"])
      if (c["check"] == "optimization") {
        ++optimization_checks;
        EXPECT_EQ(c["violations"], 0) << b["file"];
        EXPECT_TRUE(fs::exists(fs::path(b["run_dir"].get<std::string>()) / "result.json")) << b["file"];
      }
  EXPECT_EQ(optimization_checks, optimization_baselines);
  EXPECT_GE(optimization_checks, 2);
}

}  // namespace
}  // namespace safeprio::engine
