// `safeprio report DIR`: every figure of a directory plus DIR/report.md.
#include "safeprio/reports/report.hpp"

#include "data/markup.hpp"
#include "figures/run_panels.hpp"
#include "safeprio/reports/model_geometry.hpp"
#include "safeprio/optimize/file_output.hpp"
#include "safeprio/optimize/text.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace safeprio::reports {
namespace {


// The animation, shown inline like a PNG (browsers and code-hosting pages play WebP).
void write_animation(std::ostringstream& md, const ReportAnimation& a, const std::filesystem::path& dir,
                     std::vector<std::filesystem::path>& written) {
  md << "## " << a.file << "\n\n";
  if (!a.webp.empty()) {
    const auto path = dir / a.file;
    optimize::write_file_atomic(
        path, std::string_view(reinterpret_cast<const char*>(a.webp.data()), a.webp.size()));
    written.push_back(path);
    md << "![" << a.file << "](" << a.file << ")\n\n" << a.caption << "\n\n| quantity | value |\n|---|---|\n";
    for (const auto& [what, value] : a.numbers) md << "| " << md_escape(what) << " | " << md_escape(value) << " |\n";
    md << "\n";
    if (!a.mp4.empty()) {
      const auto mp4 = dir / "animation.mp4";
      optimize::write_file_atomic(mp4, std::string_view(reinterpret_cast<const char*>(a.mp4.data()), a.mp4.size()));
      written.push_back(mp4);
      md << "The same frames as a video: [animation.mp4](animation.mp4) (MP4, fourcc " << a.mp4_codec << ").\n\n";
    } else {
      md << "> **No MP4:** " << md_escape(a.mp4_note) << "\n\n";
    }
  }
  for (const auto& p : a.problems) md << "> **Missing input:** " << md_escape(p) << "\n>\n";
  md << "\n";
}

void write_figures(std::ostringstream& md, std::vector<ReportFigure>& figures, const std::filesystem::path& dir,
                   std::vector<std::filesystem::path>& written) {
  for (auto& f : figures) {
    const auto path = dir / f.file;
    f.figure.save(path);
    written.push_back(path);
    md << "## " << f.file << "\n\n![" << f.file << "](" << f.file << ")\n\n" << f.caption << "\n\n";
    if (!f.numbers.empty()) {
      md << "| quantity | value |\n|---|---|\n";
      for (const auto& [what, value] : f.numbers) md << "| " << md_escape(what) << " | " << md_escape(value) << " |\n";
      md << "\n";
    }
    std::set<std::string> seen;
    for (const auto& p : f.problems) {
      if (p.empty() || !seen.insert(p).second) continue;
      md << "> **Missing input:** " << md_escape(p) << "\n>\n";
    }
    if (!seen.empty()) md << "\n";
  }
}

/// How the benchmark judged feasibility and success, from results.json.
std::string judging_text(const BenchData& b) {
  std::ostringstream md;
  if (b.kind == "robot")
    return "Feasible: every constraint value of a full rollout of the best is ≤ 0 (tolerance τ = 0; m2 = Σ max(0, "
           "g_j) of that rollout). m4 = f(x_best) = −φ, minimized. No optimum is known: m1 and successes do not apply.";
  md << "Feasible: summed violation m2 = Σ max(0, g_j) ≤ τ = ";
  if (std::isfinite(b.feasibility_tolerance)) {
    md << format_number(b.feasibility_tolerance) << " (absolute, the same rule for every algorithm)";
  } else {
    md << "not stated in results.json (older file)";
  }
  md << ". Success: feasible and f − f* ≤ "
     << (std::isfinite(b.success_tolerance) ? format_number(b.success_tolerance) : std::string("(not stated)"))
     << "·max(1, |f*|).";
  return md.str();
}

/// Per (problem, algorithm): the runs, their medians, the unsafe
/// evaluations pooled and, for `bench robot`, how many bests touch an
/// obstacle with their geometry, with a plain warning under the table.
std::string summary_table(const BenchData& b) {
  std::ostringstream md, warnings;
  const bool robot = b.kind == "robot";
  md << "| problem | algorithm | runs | " << (robot ? "feasible" : "successes")
     << " | median m1 | median m2 | median m3 | median m4 | unsafe evaluations |" << (robot ? " bests touching |" : "")
     << "\n|---|---|---|---|---|---|---|---|---|" << (robot ? "---|" : "") << "\n";
  for (const auto& p : b.problems) {
    for (const auto& a : b.algos) {
      std::vector<double> m[4];
      int n = 0, ok = 0, audited = 0, touching = 0;
      long unsafe = 0, evaluations = 0;
      bool unsafe_recorded = true;
      std::string first_touch;
      for (const auto& r : b.runs) {
        if (r.problem != p || r.algo != a) continue;
        ++n;
        ok += (robot ? r.feasible : r.success) ? 1 : 0;
        const double v[4] = {r.m1, r.m2, r.m3, r.m4};
        for (int k = 0; k < 4; ++k) {
          if (std::isfinite(v[k])) m[k].push_back(v[k]);
        }
        unsafe_recorded = unsafe_recorded && r.unsafe_evaluations >= 0;
        unsafe += std::max(0L, r.unsafe_evaluations);
        evaluations += r.evaluations;
        if (r.geometry_touches < 0) continue;
        ++audited;
        touching += r.geometry_touches;
        if (r.geometry_touches == 1 && first_touch.empty())
          first_touch = "repetition " + std::to_string(r.rep) + ": " + r.geometry_summary;
      }
      if (n == 0) continue;
      md << "| " << p << " | " << a << " | " << n << " | " << ok << " |";
      for (auto& v : m) {
        std::sort(v.begin(), v.end());
        md << " " << format_number(quantile_sorted(v, 0.5)) << " |";
      }
      md << " "
         << (unsafe_recorded ? std::to_string(unsafe) + " of " + std::to_string(evaluations) + " (" +
                                   format_number(evaluations > 0 ? 100.0 * static_cast<double>(unsafe) /
                                                                       static_cast<double>(evaluations)
                                                                 : 0.0) +
                                   " %)"
                             : std::string("not recorded"))
         << " |";
      if (robot)
        md << " " << (audited > 0 ? std::to_string(touching) + " of " + std::to_string(audited) : std::string("not audited"))
           << " |";
      md << "\n";
      if (touching > 0)
        warnings << "> **UNSAFE GEOMETRY.** " << touching << " of " << audited << " bests of " << md_escape(a) << " on "
                 << md_escape(p)
                 << " touch or penetrate an obstacle with their geometry (the whole-geometry audit of every link, "
                    "cells/" << md_escape(p) << "__" << md_escape(a) << "/audit.json), feasible by the scenario's "
                    "constraints or not; e.g. " << md_escape(first_touch) << ".\n>\n";
    }
  }
  if (!warnings.str().empty())
    md << "\n" << warnings.str()
       << "> The check points do not cover the whole robot; constrain the links "
          "(`constraints.obstacle_distance.links: all`, docs/GEOMETRY.md).\n";
  return md.str();
}

}  // namespace

// A solution whose geometry touches an obstacle, said plainly: most of all
// when the scenario's own constraints call it safe (docs/GEOMETRY.md).
static std::string geometry_warning(const RunData& run) {
  if (!run.audit) return "";
  std::ostringstream md;
  const GeometryAuditInfo& a = *run.audit;
  if (a.touches) {
    md << "> **UNSAFE GEOMETRY.** "
       << (a.violated == 0 ? "The best solution violates none of the scenario's constraints, yet its geometry "
                             "touches or penetrates an obstacle: "
                           : "The best solution's geometry touches or penetrates an obstacle: ")
       << md_escape(a.summary)
       << ". The check points do not cover the whole robot; constrain the links "
          "(`constraints.obstacle_distance.links: all`, docs/GEOMETRY.md).\n\n";
  }
  if (!a.not_checked.empty()) {
    md << "> Links without collision geometry, not checked by the audit: ";
    for (std::size_t i = 0; i < a.not_checked.size(); ++i) md << (i ? ", " : "") << md_escape(a.not_checked[i]);
    md << ".\n\n";
  }
  return md.str();
}

DirectoryKind detect_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw InputError(dir.string() + ": not a directory");
  if (std::filesystem::exists(dir / "results.json", ec)) return DirectoryKind::kBenchmark;
  for (const char* f : {"result.json", "log.csv", "best_rollout.csv"}) {
    if (std::filesystem::exists(dir / f, ec)) return DirectoryKind::kRun;
  }
  throw InputError(dir.string() +
                   ": neither a benchmark directory (results.json) nor a run directory (result.json, log.csv, "
                   "best_rollout.csv)");
}

std::vector<std::filesystem::path> write_report(const std::filesystem::path& dir, const ReportOptions& options) {
  std::vector<std::filesystem::path> written;
  std::ostringstream md;
  if (detect_directory(dir) == DirectoryKind::kBenchmark) {
    const BenchData bench = load_bench(dir);
    auto figures = bench_figures(bench);
    md << "# Benchmark report: " << dir.filename().string() << "\n\n";
    if (!bench.command.empty()) md << "Command: `" << bench.command << "`\n\n";
    md << "Problems: " << bench.problems.size() << ", algorithms: " << bench.algos.size()
       << ", repetitions: " << bench.reps << ", budget: " << bench.budget << " evaluations, runs: " << bench.runs.size()
       << ".\n\n"
       << judging_text(bench) << "\n\n"
       << summary_table(bench) << "\n";
    write_figures(md, figures, dir, written);
  } else {
    const RunData run = load_run(dir);
    std::unique_ptr<RobotGeometry> loaded;
    std::string why_not;
    const RobotGeometry* robot = options.robot;
    if (robot == nullptr && options.load_robot) {
      loaded = robot_geometry_for(run, why_not, options.packages);
      robot = loaded.get();
    }
    auto figures = run_figures(run, robot, why_not);
    md << "# Run report: " << (run.result ? run.result->scenario : dir.filename().string()) << "\n\n";
    if (run.result) {
      const auto& r = *run.result;
      md << "| | |\n|---|---|\n"
         << "| algorithm | " << md_escape(r.algo) << " |\n"
         << "| seed | " << r.seed << " |\n"
         << "| best fitness φ | " << format_number(r.best_fitness) << " |\n"
         << "| start fitness φ | " << format_number(r.start_fitness) << " |\n"
         << "| violated constraints | " << r.violations << " |\n"
         << "| evaluations | " << r.evaluations << " |\n"
         << "| unsafe rollouts (violated or stopped early) | "
         << (r.unsafe_evaluations < 0 ? std::string("not recorded")
                                      : std::to_string(r.unsafe_evaluations) + " (" +
                                            format_number(100.0 * r.unsafe_fraction) + " %, summed violation " +
                                            format_number(r.unsafe_violation) + ")")
         << " |\n"
         << "| repetitions | " << r.repetitions.size() << " |\n";
      if (r.robust_rollouts > 1)
        md << "| rollouts per candidate K | " << r.robust_rollouts << " (fitness: " << md_escape(r.robust_fitness)
           << ", aggregate of the best " << format_number(r.robust_aggregate_fitness)
           << (robust_figures_apply(run) ? "; robustness.png and paths.png show the best's K rollouts"
                                         : "; robust_rollouts.csv missing: no bands")
           << ") |\n";
      md << "| whole geometry (audit.json) | "
         << (run.audit ? md_escape(run.audit->summary)
                       : run.audit_error.empty() ? std::string("not audited: run `safeprio audit DIR`")
                                                 : md_escape(run.audit_error))
         << " |\n";
      md
         << "| wall time | " << format_number(r.wall_s) << " s |\n\n";
      md << geometry_warning(run);
      if (r.repetitions.empty()) md << "> This run has no repetitions listed: spreads are not shown.\n\n";
    } else {
      md << "> **Missing input:** " << md_escape(run.result_error) << "\n\n";
    }
    write_figures(md, figures, dir, written);
    write_animation(md, run_animation(run, robot, why_not), dir, written);
  }
  const auto md_path = dir / "report.md";
  optimize::write_text(md_path, md.str());
  written.push_back(md_path);
  const auto html_path = dir / "report.html";
  optimize::write_text(html_path, report_html(md.str(), dir));
  written.push_back(html_path);
  return written;
}

}  // namespace safeprio::reports
