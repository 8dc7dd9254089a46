// A benchmark directory (`safeprio bench analytic`, docs/FORMATS.md).
#pragma once

#include "safeprio/reports/csv.hpp"

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace safeprio::reports {

struct BenchRun {
  std::string problem, algo;
  int rep = 0;
  double m1 = 0, m2 = 0, m3 = 0, m4 = 0;  ///< paper Sec. IV metrics (NaN if absent)
  double f_best = 0, f_star = 0;
  long evaluations = 0, objective_evaluations = 0, constraint_evaluations = 0;
  bool feasible = false, success = false;
  double wall_s = 0;
  /// Unsafe evaluations the method executed (docs/SAFE_LEARNING.md); −1 when
  /// results.json does not record them.
  long unsafe_evaluations = -1;
  /// `bench robot`: the whole-geometry audit of the best (docs/GEOMETRY.md):
  /// 1 it touches or penetrates an obstacle, 0 clear, −1 not audited (an
  /// analytic benchmark, a robot whose geometry did not load, an older file).
  int geometry_touches = -1;
  std::string geometry_summary;  ///< the audit's one line ("" when not audited)
  /// [evaluations, best feasible f (NaN before the first), violation of the
  /// current best, unsafe evaluations so far (NaN when not recorded)]
  std::vector<std::array<double, 4>> trace;
};

struct BenchData {
  std::filesystem::path dir;
  std::string command;
  /// "robot" for `bench robot` (no optimum: m1 absent, convergence of f
  /// itself), else "analytic".
  std::string kind = "analytic";
  std::vector<std::string> problems, algos;  ///< in results.json order
  int reps = 0;
  long budget = 0;
  /// τ the benchmark judged feasibility by (Σ max(0, g_j) <= τ); NaN when
  /// results.json does not state it (files from before it was recorded).
  double feasibility_tolerance = 0;
  /// Success margin on f − f*, relative to max(1, |f*|); NaN when absent.
  double success_tolerance = 0;
  std::vector<BenchRun> runs;
};

/// Parses results.json text; throws InputError naming `source` and the key.
BenchData parse_bench_results(const std::string& json_text, const std::string& source);
/// Reads DIR/results.json; throws InputError when it is missing or corrupt.
BenchData load_bench(const std::filesystem::path& dir);

}  // namespace safeprio::reports
