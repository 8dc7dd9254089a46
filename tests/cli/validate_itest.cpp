// `safeprio validate`: a robust optimization's result re-evaluated on fresh
// perturbations; the summary and figure are written, results do not depend
// on the thread count, the threshold gates the exit code, bad input exits 2
// and an unwritable output exits 74.
#include "common/command_run.hpp"
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using safeprio::test::CommandRun;
CommandRun run_cli(const std::string& args) { return safeprio::test::run_safeprio(args); }

fs::path test_dir(const std::string& name) { return safeprio::test::cli_test_dir("validate", name); }

fs::path write_scenario(const fs::path& dir, const std::string& file, const std::string& text) {
  return testing::write_scenario_file(dir / file, text);
}

nlohmann::json read_json(const fs::path& path) { return nlohmann::json::parse(std::ifstream(path)); }

TEST(ValidateCli, WritesTheSummaryAndFigureAndGatesOnTheThreshold) {
  const fs::path dir = test_dir("gate");
  const std::string text = testing::edited("rb1_robust", "duration: 20", "duration: 1");
  const fs::path scenario = write_scenario(dir, "short_rb1_robust.yaml", text);
  const fs::path run = dir / "run";
  const CommandRun optimize =
      run_cli("optimize " + scenario.string() + " --budget 6 --quiet --no-report --threads 2 --out " + run.string());
  ASSERT_EQ(optimize.exit_code, 0) << optimize.output;
  const nlohmann::json result = read_json(run / "result.json");
  EXPECT_EQ(result["robustness"]["rollouts"], 8);

  std::vector<nlohmann::json> summaries;
  for (int threads : {1, 2}) {
    const fs::path out = dir / ("validation_" + std::to_string(threads));
    const CommandRun r = run_cli("validate " + scenario.string() + " --result " + (run / "result.json").string() +
                                 " --samples 12 --threads " + std::to_string(threads) + " --out " + out.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("fresh perturbations safe"), std::string::npos) << r.output;
    ASSERT_TRUE(fs::exists(out / "validation.png"));
    EXPECT_GT(fs::file_size(out / "validation.png"), 1000u);
    nlohmann::json j = read_json(out / "validation.json");
    EXPECT_EQ(j["samples"], 12);
    EXPECT_EQ(j["per_sample"].size(), 12u);
    EXPECT_EQ(j["constraints"].size(), result["n_constraints"].get<std::size_t>());
    int safe = 0;
    for (const auto& s : j["per_sample"]) safe += s["safe"].get<bool>() ? 1 : 0;
    EXPECT_EQ(j["safe"], safe);
    // The nominal rollout's whole geometry: the KUKA stays 4 cm from the wall.
    EXPECT_EQ(j["audit"]["touches"], false) << j["audit"].dump();
    EXPECT_NE(r.output.find("geometry: clear"), std::string::npos) << r.output;
    EXPECT_DOUBLE_EQ(j["safe_fraction"].get<double>(), safe / 12.0);
    j.erase("result");
    summaries.push_back(j);
  }
  EXPECT_EQ(summaries[0].dump(), summaries[1].dump());  // thread count independent

  // Another validation seed gives other perturbations.
  const fs::path other = dir / "validation_seed";
  ASSERT_EQ(run_cli("validate " + scenario.string() + " --result " + (run / "result.json").string() +
                    " --samples 12 --seed 77 --out " + other.string())
                .exit_code,
            0);
  EXPECT_NE(read_json(other / "validation.json")["per_sample"].dump(), summaries[0]["per_sample"].dump());

  // The gate: a threshold above the safe fraction fails with 1 (the files are still written).
  const double fraction = summaries[0]["safe_fraction"].get<double>();
  if (fraction < 1.0) {
    const CommandRun gated = run_cli("validate " + scenario.string() + " --result " + (run / "result.json").string() +
                                     " --samples 12 --threshold 1 --out " + (dir / "gated").string());
    EXPECT_EQ(gated.exit_code, 1) << gated.output;
    EXPECT_NE(gated.output.find("below the threshold"), std::string::npos) << gated.output;
  }
  if (fraction > 0.0) {
    EXPECT_EQ(run_cli("validate " + scenario.string() + " --result " + (run / "result.json").string() +
                      " --samples 12 --threshold " + std::to_string(fraction / 2) + " --out " + (dir / "pass").string())
                  .exit_code,
              0);
  }
}

// The stored E1 best is safe at the paper's check points, but its right
// hand enters the wall by 3 mm at t = 2.8 s (docs/GEOMETRY.md): validate
// says so and exits 1, whatever the perturbed samples give.
TEST(ValidateCli, ANominalRolloutWhoseGeometryTouchesFails) {
  const fs::path dir = test_dir("touch");
  // The bundled scenario, the whole 20 s (the priority profile's RBF
  // centres scale with the duration).
  const std::string scenario = "icub_e1_robust";
  const nlohmann::json baseline = read_json(SAFEPRIO_SOURCE_DIR "/assets/baselines/icub_e1.json");
  const fs::path result = dir / "result.json";
  std::ofstream(result) << nlohmann::json{{"best_params", baseline["solution"]["params"]}}.dump();
  const CommandRun r = run_cli("validate " + scenario + " --result " + result.string() +
                               " --samples 2 --out " + (dir / "validation").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("UNSAFE GEOMETRY"), std::string::npos) << r.output;
  const nlohmann::json j = read_json(dir / "validation" / "validation.json");
  EXPECT_EQ(j["audit"]["touches"], true);
  double closest = 1.0;
  for (const auto& pair : j["audit"]["obstacles"]) closest = std::min(closest, pair["distance_m"].get<double>());
  EXPECT_LT(closest, 0.0) << j["audit"].dump();
}

TEST(ValidateCli, BadInputExitsTwoAndAnUnwritableOutputSeventyFour) {
  const fs::path dir = test_dir("bad");
  const fs::path scenario = write_scenario(dir, "short_rb1_robust.yaml", testing::edited("rb1_robust", "duration: 20", "duration: 0.2"));
  const fs::path nominal = write_scenario(dir, "short_rb1.yaml", testing::edited("rb1", "duration: 20", "duration: 0.2"));
  const fs::path good = dir / "good.json";
  std::ofstream(good) << R"({"best_params": [0, 0, 0, 0, 0, 14, 14, 14, 14, 14, 0, 0, 0, 0, 0]})";
  const fs::path short_params = dir / "short.json";
  std::ofstream(short_params) << R"({"best_params": [0, 1]})";
  const fs::path broken = dir / "broken.json";
  std::ofstream(broken) << "{not json";

  CommandRun r = run_cli("validate " + scenario.string() + " --result " + short_params.string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("best_params: expected 15 values"), std::string::npos) << r.output;
  r = run_cli("validate " + scenario.string() + " --result " + broken.string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("not valid JSON"), std::string::npos) << r.output;
  r = run_cli("validate " + nominal.string() + " --result " + good.string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("robustness"), std::string::npos) << r.output;
  r = run_cli("validate " + scenario.string() + " --result " + good.string() + " --samples 0 --out " + (dir / "o").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;

  // The output "folder" is a file: nothing can be written there.
  const fs::path blocked = dir / "blocked";
  std::ofstream(blocked) << "a file";
  r = run_cli("validate " + scenario.string() + " --result " + good.string() + " --samples 2 --out " + blocked.string());
  EXPECT_EQ(r.exit_code, 74) << r.output;
}

}  // namespace
}  // namespace safeprio::engine
