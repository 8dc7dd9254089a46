// Scenario texts for the rollout tests: RB1/RB2 from assets/scenarios, and
// small variants (shorter episodes, other tasks) built by editing the YAML.
#pragma once

#include "safeprio/engine/scenario/scenario.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace safeprio::engine::testing {

inline std::string scenario_dir() { return SAFEPRIO_SOURCE_DIR "/assets/scenarios"; }
inline std::string scenario_path(const std::string& name) { return scenario_dir() + "/" + name + ".yaml"; }

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// The text of a bundled scenario with `from` replaced by `to` (must occur).
inline std::string edited(const std::string& name, const std::string& from, const std::string& to) {
  std::string text = read_text(scenario_path(name));
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("test fixture: '" + from + "' not in " + name);
  return text.replace(at, from.size(), to);
}

/// The message of the ScenarioError thrown by `f` ("(no error)" when none is).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

inline Scenario parse_text(const std::string& text, const std::string& label = "test.yaml") {
  return parse_scenario(text, label, scenario_dir());
}

/// A bundled scenario's text with its robot's URDF path (relative to
/// assets/scenarios) made absolute, so that the file works from any folder.
inline std::string with_absolute_urdf(std::string text) {
  const std::string from = "urdf: ../robots/", to = "urdf: " + scenario_dir() + "/../robots/";
  text.replace(text.find(from), from.size(), to);
  return text;
}

/// Writes with_absolute_urdf(text) to `path` (creating its folder) and returns the path.
inline std::filesystem::path write_scenario_file(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path) << with_absolute_urdf(text);
  return path;
}

/// RB1 shortened to `duration_s` (for fast tests of the machinery).
inline std::string short_rb(const std::string& name, const std::string& duration_s) {
  std::string text = edited(name, "duration: 20", "duration: " + duration_s);
  return text;
}

/// E1 started from the stored E1 baseline's priorities (assets/baselines/
/// icub_e1.json): safe at the paper's check points, yet its right hand ends
/// 1-6 mm inside the wall (the whole-geometry audit, docs/GEOMETRY.md). The
/// scenario keeps its name and constraints, so its runs compare with E1's.
inline std::string icub_e1_touching_start() {
  const std::string baseline = read_text(SAFEPRIO_SOURCE_DIR "/assets/baselines/icub_e1.json");
  const auto solution = baseline.find("\"solution\"");
  const auto open = baseline.find('[', baseline.find("\"params\"", solution));
  const auto close = baseline.find(']', open);
  if (solution == std::string::npos || open == std::string::npos || close == std::string::npos)
    throw std::logic_error("test fixture: no solution.params in assets/baselines/icub_e1.json");
  std::string text = read_text(scenario_path("icub_e1"));
  const auto at = text.find("  start: [");
  if (at == std::string::npos) throw std::logic_error("test fixture: no optimizer start in icub_e1.yaml");
  return text.replace(at, text.find('\n', at) - at, "  start: " + baseline.substr(open, close - open + 1));
}

}  // namespace safeprio::engine::testing
