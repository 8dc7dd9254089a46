// Figures and report.md of a run or benchmark directory (`safeprio report DIR`).
#pragma once

#include "safeprio/reports/bench_data.hpp"
#include "safeprio/reports/figure.hpp"
#include "safeprio/reports/robot_geometry.hpp"
#include "safeprio/reports/run_data.hpp"

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace safeprio::reports {

/// One PNG of a report with the numbers report.md prints under it.
struct ReportFigure {
  std::string file;     ///< file name inside the directory, e.g. "convergence.png"
  std::string caption;  ///< what the reader sees, one sentence
  Figure figure;
  std::vector<std::pair<std::string, std::string>> numbers;  ///< (what, value with unit)
  std::vector<std::string> problems;  ///< inputs missing or unreadable for this figure
};

/// Figures of a run directory, in this order (docs/FORMATS.md): convergence, priorities,
/// torques, joints, errors and distances, paths, filmstrip, CMA-ES internals,
/// summary. Missing inputs give panels that say what is missing.
/// `no_robot_reason` says why `robot` is null (shown on the filmstrip).
std::vector<ReportFigure> run_figures(const RunData& run, const RobotGeometry* robot = nullptr,
                                      const std::string& no_robot_reason = {});
/// Per problem: box plots of m1..m4 per algorithm and the convergence of f − f*.
std::vector<ReportFigure> bench_figures(const BenchData& bench);

enum class DirectoryKind { kRun, kBenchmark };
/// results.json ⇒ benchmark; result.json, log.csv or best_rollout.csv ⇒ run;
/// otherwise InputError naming the directory and the files looked for.
DirectoryKind detect_directory(const std::filesystem::path& dir);

struct ReportOptions {
  const RobotGeometry* robot = nullptr;  ///< robot meshes for the filmstrip (optional)
  /// Without `robot`: load it from config.yaml's URDF (needs the engine).
  bool load_robot = true;
  /// package NAME → DIR for the robot's meshes, searched after config.yaml's
  /// robot.packages and before the environment (`safeprio report --package`).
  std::map<std::string, std::string> packages;
};

/// Writes every figure of DIR plus DIR/report.md; returns the files written
/// (PNGs in figure order, then report.md). Throws InputError when DIR is not
/// a run or benchmark directory or results.json is unreadable.
std::vector<std::filesystem::path> write_report(const std::filesystem::path& dir, const ReportOptions& options = {});

}  // namespace safeprio::reports
