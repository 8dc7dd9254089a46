// Figures and report.md of a run or benchmark directory (`safeprio report DIR`).
#pragma once

#include "safeprio/reports/bench_data.hpp"
#include "safeprio/reports/figure.hpp"
#include "safeprio/reports/robot_geometry.hpp"
#include "safeprio/reports/run_data.hpp"

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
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
/// torques, joints, errors and distances, paths, balance (a floating base only),
/// robustness (K > 1 only), filmstrip, CMA-ES internals, summary. Missing inputs give panels that say what is missing.
/// `no_robot_reason` says why `robot` is null (shown on the filmstrip).
std::vector<ReportFigure> run_figures(const RunData& run, const RobotGeometry* robot = nullptr,
                                      const std::string& no_robot_reason = {});
/// True when best_rollout.csv is a floating-base rollout's (a base_z column
/// and per foot fn_FRAME): run_figures then adds balance.png after paths.png.
bool balance_figure_applies(const RunData& run);
/// balance.png (docs/FORMATS.md): per foot the CoP in its sole and the normal
/// and tangential forces against μ × normal force, the CoM projection in the
/// support polygon and the base height, over time. `limits` (config.yaml's
/// constraints.balance) gives the margin and threshold lines and the
/// violated samples; without it neither is drawn. Columns the series lacks
/// (com_*, sole_*) leave their panels with a message, never an error.
ReportFigure balance_figure(const RunData& run, const std::optional<BalanceLimits>& limits);

/// The best rollout as an animated WebP (`animation.webp`: one frame every
/// 0.25 s of simulated time, the filmstrip's scene). Without a rollout the
/// bytes are empty and `problems` says why.
struct ReportAnimation {
  std::string file;
  std::string caption;
  std::vector<std::uint8_t> webp;
  /// The same frames as an MP4 (`animation.mp4`, OpenCV's VideoWriter) when
  /// its backend has an encoder; otherwise empty and `mp4_note` says why.
  std::vector<std::uint8_t> mp4;
  std::string mp4_codec;  ///< the fourcc that encoded `mp4`
  std::string mp4_note;
  int frames = 0, width = 0, height = 0;
  std::vector<std::pair<std::string, std::string>> numbers;
  std::vector<std::string> problems;
};
ReportAnimation run_animation(const RunData& run, const RobotGeometry* robot = nullptr,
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

/// Writes every figure of DIR plus DIR/report.md and DIR/report.html; returns
/// the files written (PNGs in figure order, then report.md, report.html). Throws InputError when DIR is not
/// a run or benchmark directory or results.json is unreadable.
std::vector<std::filesystem::path> write_report(const std::filesystem::path& dir, const ReportOptions& options = {});

/// report.md (as write_report writes it) as one self-contained HTML page:
/// the images it names, read from `dir`, embedded as base64 data: URIs.
std::string report_html(const std::string& markdown, const std::filesystem::path& dir);
/// RFC 4648 base64 with padding.
std::string base64_encode(const std::string& bytes);

}  // namespace safeprio::reports
