// `safeprio audit`: the whole-geometry audit of stored solutions, end to end.
// Exit 1 when a solution's geometry touches an obstacle (the stored E1 best:
// its right hand 3 mm inside the wall, docs/GEOMETRY.md), 0 when every link
// stays clear (the stored RB1 best, 4 cm from the wall), 2 on bad input; the
// JSON names each pair's closest approach and when it happened.
#include "common/command_run.hpp"
#include "engine/scenario_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
using safeprio::test::CommandRun;
CommandRun run_cli(const std::string& args) { return safeprio::test::run_safeprio(args); }

fs::path test_dir(const std::string& name) { return safeprio::test::cli_test_dir("audit", name); }

nlohmann::json read_json(const fs::path& path) { return nlohmann::json::parse(std::ifstream(path)); }

// The closest obstacle pair of an audit: {link, distance}.
std::pair<std::string, double> closest(const nlohmann::json& audit) {
  std::pair<std::string, double> best{"", std::numeric_limits<double>::infinity()};
  for (const auto& pair : audit["obstacles"])
    if (pair["distance_m"].get<double>() < best.second) best = {pair["link"].get<std::string>(), pair["distance_m"]};
  return best;
}

const std::string kBaselines = SAFEPRIO_SOURCE_DIR "/assets/baselines/";

TEST(AuditCli, ABaselineThatTouchesExitsOneAndNamesTheLink) {
  const fs::path dir = test_dir("touch");
  const CommandRun r = run_cli("audit " + kBaselines + "icub_e1.json --out " + (dir / "audit.json").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("1 of 1 solutions touch"), std::string::npos) << r.output;
  const nlohmann::json j = read_json(dir / "audit.json");
  EXPECT_EQ(j["touching"], 1);
  ASSERT_EQ(j["audits"].size(), 1u);
  const nlohmann::json& a = j["audits"][0];
  EXPECT_EQ(a["touches"], true);
  EXPECT_EQ(a["violated_constraints"], 0);  // safe at the paper's check points
  const auto [link, distance] = closest(a);
  EXPECT_EQ(link, "r_hand");
  EXPECT_LT(distance, -0.001);
  EXPECT_GT(distance, -0.006);
  EXPECT_TRUE(a["not_checked"].empty());
}

TEST(AuditCli, AClearBaselineExitsZeroAndARunDirectoryIsAuditedWithItsRepetitions) {
  const fs::path dir = test_dir("clear");
  const CommandRun r = run_cli("audit " + kBaselines + "rb1.json --out " + (dir / "audit.json").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = read_json(dir / "audit.json");
  EXPECT_EQ(j["touching"], 0);
  const auto [link, distance] = closest(j["audits"][0]);
  EXPECT_EQ(link, "link_7");
  EXPECT_GT(distance, 0.03);

  // A run directory: its config.yaml and result.json, every repetition's best too.
  const fs::path scenario = testing::write_scenario_file(dir / "short_rb1.yaml", testing::short_rb("rb1", "1"));
  const fs::path run = dir / "run";
  const CommandRun optimize = run_cli("optimize " + scenario.string() + " --budget 4 --reps 2 --quiet --no-report --out " +
                                      run.string());
  ASSERT_EQ(optimize.exit_code, 0) << optimize.output;
  // optimize wrote the best's audit; `audit` of the directory gives the same.
  const CommandRun audit =
      run_cli("audit " + run.string() + " --all-repetitions --out " + (dir / "run_audit.json").string());
  EXPECT_EQ(audit.exit_code, 0) << audit.output;
  const nlohmann::json all = read_json(dir / "run_audit.json");
  ASSERT_EQ(all["audits"].size(), 3u);  // the best and two repetitions
  EXPECT_EQ(all["audits"][0]["obstacles"].dump(), read_json(run / "audit.json")["audits"][0]["obstacles"].dump());
}

TEST(AuditCli, BadInputExitsTwoNamingTheFile) {
  const fs::path dir = test_dir("bad");
  const CommandRun missing = run_cli("audit " + (dir / "nothing.json").string());
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  std::ofstream(dir / "result.json") << R"({"best_params": [1, 2]})";
  // No config.yaml beside it and no --scenario.
  const CommandRun orphan = run_cli("audit " + (dir / "result.json").string());
  EXPECT_EQ(orphan.exit_code, 2) << orphan.output;
  EXPECT_NE(orphan.output.find("config.yaml does not exist"), std::string::npos) << orphan.output;
  // Parameters that do not fit the scenario.
  const CommandRun wrong =
      run_cli("audit " + (dir / "result.json").string() + " --scenario " + testing::scenario_dir() + "/rb1.yaml");
  EXPECT_EQ(wrong.exit_code, 2) << wrong.output;
  EXPECT_NE(wrong.output.find("result.json"), std::string::npos) << wrong.output;
  std::ofstream(dir / "nan.json") << R"({"best_params": [null]})";
  const CommandRun nan = run_cli("audit " + (dir / "nan.json").string() + " --scenario " + testing::scenario_dir() +
                                 "/rb1.yaml");
  EXPECT_EQ(nan.exit_code, 2) << nan.output;
}

}  // namespace
}  // namespace safeprio::engine
