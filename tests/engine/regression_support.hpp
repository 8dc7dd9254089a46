// Fixtures of the regression tests: short scenario files that baselines can
// point at, fresh output folders, JSON files, and the executable.
#pragma once

#include "common/command_run.hpp"
#include "engine/scenario_support.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>

namespace safeprio::engine::testing {

namespace fs = std::filesystem;

/// An empty folder of its own for one test.
inline fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "regression" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// RB1 shortened to `duration_s` as a file in `dir` (URDF path made absolute,
/// so the file works from anywhere), with a small budget.
inline fs::path write_short_rb1(const fs::path& dir, const std::string& duration_s = "2", long budget = 12) {
  std::string text = with_absolute_urdf(short_rb("rb1", duration_s));
  const std::string budget_from = "budget: 400";
  text.replace(text.find(budget_from), budget_from.size(), "budget: " + std::to_string(budget));
  const fs::path path = dir / "short_rb1.yaml";
  std::ofstream(path) << text;
  return path;
}

inline nlohmann::json read_json(const fs::path& path) { return nlohmann::json::parse(std::ifstream(path)); }
inline void write_json(const fs::path& path, const nlohmann::json& j) { std::ofstream(path) << j.dump(2) << "\n"; }

using safeprio::test::CommandRun;
#ifdef SAFEPRIO_EXE
using safeprio::test::run_safeprio;
#endif

}  // namespace safeprio::engine::testing
