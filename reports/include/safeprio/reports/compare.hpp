// `safeprio compare RUN_A RUN_B`: two run directories of the same scenario
// (e.g. before and after a controller change) side by side — a table of φ,
// violations, the closest approach to each constraint and the evaluations,
// and overlay figures with A and B in two colours. Also pairs the run
// directories (and checks) of two `safeprio regress --out` directories.
#pragma once

#include "safeprio/reports/report.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace safeprio::reports {

struct CompareOptions {
  /// B is worse when φ_B < φ_A − fitness_tolerance (φ is maximized).
  double fitness_tolerance = 1e-6;
};

/// The closest approach of the best solution's trajectory (best_rollout.csv)
/// to one limit: the smallest margin over time, in the limit's unit; < 0 is
/// beyond it. Joint limits are taken on both sides (q, q̇, u: distance to the
/// nearer bound), distances against the clearance.
struct Approach {
  std::string name;  ///< "q_<joint>", "qd_<joint>", "tau_<joint>", "dist_<checkpoint>__<obstacle>"
  std::string unit;
  double a = 0, b = 0;  ///< NaN when that run has no such column
};

struct RunComparison {
  std::string name;  ///< the baseline's name for regress directories, else ""
  std::filesystem::path a, b;
  std::string scenario;
  double fitness_a = 0, fitness_b = 0;
  long violations_a = 0, violations_b = 0;
  long evaluations_a = 0, evaluations_b = 0;
  /// Unsafe rollouts of the learning (−1: not recorded) and their fraction
  /// (docs/SAFE_LEARNING.md); shown, not part of the verdict.
  long unsafe_a = -1, unsafe_b = -1;
  double unsafe_fraction_a = 0, unsafe_fraction_b = 0;
  /// The whole-geometry audits of the bests (audit.json, docs/GEOMETRY.md):
  /// 1 touches an obstacle, 0 clear, −1 not audited; the closest approach
  /// (m) and the audit's line. B is worse when its best touches and A's does not.
  int touches_a = -1, touches_b = -1;
  double closest_a = 0, closest_b = 0;
  std::string geometry_a, geometry_b;
  std::vector<Approach> approaches;
  /// result.json constraints that B violates (> 0) and A does not.
  std::vector<std::string> newly_violated;
  bool identical = false;  ///< every compared number equal (bitwise)
  bool worse = false;
  std::vector<std::string> reasons;  ///< why B is worse
};

/// A regress check (regression.json) in both directories.
struct CheckComparison {
  std::string baseline, check;
  double fitness_a = 0, fitness_b = 0;
  int violations_a = 0, violations_b = 0;
  bool worse = false;
};

struct Comparison {
  std::vector<RunComparison> runs;
  std::vector<CheckComparison> checks;  ///< regress directories only
  bool worse() const;
  bool identical() const;
};

/// Compares two loaded runs; throws InputError when a result.json is missing
/// or the two are not of the same scenario (name and constraint names).
RunComparison compare_runs(const RunData& a, const RunData& b, const CompareOptions& options = {});

/// Overlay figures of A (blue) and B (orange): convergence, priorities,
/// torques relative to limits, task errors, check point distances and
/// end effector paths.
std::vector<ReportFigure> compare_figures(const RunData& a, const RunData& b);

/// Run directories (result.json) or regress directories (regression.json),
/// both of one kind; throws InputError otherwise.
Comparison compare_directories(const std::filesystem::path& a, const std::filesystem::path& b,
                               const CompareOptions& options = {});

/// The table as text (the console and compare.md share it).
std::string comparison_markdown(const Comparison& comparison);

/// compare_directories + OUT/compare.md, OUT/compare.html and the figures
/// (OUT/<baseline>/ for each pair of regress run directories); returns them.
std::vector<std::filesystem::path> write_comparison(const Comparison& comparison, const std::filesystem::path& out);

}  // namespace safeprio::reports
