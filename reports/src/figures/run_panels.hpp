// Panels of the run figures. Each fills one Axes from a RunData and appends
// the numbers worth quoting in report.md; when its inputs are missing it
// says so in the panel instead of failing.
#pragma once

#include "safeprio/reports/report.hpp"

#include <string>
#include <utility>
#include <vector>

namespace safeprio::reports::panels {

using Numbers = std::vector<std::pair<std::string, std::string>>;

void fitness(Axes& ax, const RunData& run, Numbers& numbers);
void violation(Axes& ax, const RunData& run, Numbers& numbers);
/// Cumulative unsafe rollouts against evaluations (log.csv unsafe_evaluations).
void unsafe(Axes& ax, const RunData& run, Numbers& numbers);
void priorities(Axes& ax, const RunData& run, Numbers& numbers);
/// Torque of one joint in N·m with its ±effort limit.
void torque(Axes& ax, const RunData& run, const std::string& joint, Numbers& numbers);
/// |u| / effort limit of every joint on one axis (summary page).
void torque_ratio(Axes& ax, const RunData& run, Numbers& numbers);
void positions(Axes& ax, const RunData& run, Numbers& numbers);
void velocities(Axes& ax, const RunData& run, Numbers& numbers);
void task_errors(Axes& ax, const RunData& run, Numbers& numbers);
void distances(Axes& ax, const RunData& run, Numbers& numbers);
/// End effector and check point paths in the plane of `view` (top or side).
void paths(Axes& ax, const RunData& run, const View& view, const std::string& view_name, Numbers& numbers);

/// The end effector (first frame) paths of the best's perturbed rollouts
/// k ≥ 1 from robust_rollouts.csv, thin and light, under the nominal path;
/// nothing without that file. `quote`: add their spread to `numbers`.
void robust_paths(Axes& ax, const RunData& run, const View& view, bool quote, Numbers& numbers);

/// Joint names: result.json's model, else the q_<joint> columns.
std::vector<std::string> joint_names(const RunData& run);
/// Frame names of best_rollout.csv's pos_<frame>_x columns.
std::vector<std::string> frame_names(const RunData& run);
/// The repetition whose best fitness is highest among those without
/// violations (any repetition when none is feasible); 0 without result.json.
int best_repetition(const RunData& run);

}  // namespace safeprio::reports::panels

namespace safeprio::reports {

/// True for a run with K > 1 rollouts per candidate (robust_rollouts.csv
/// present, readable or not): robustness.png is drawn.
bool robust_figures_apply(const RunData& run);
/// robustness.png: the best over its K rollouts (robust_figure.cpp).
ReportFigure robustness_figure(const RunData& run);

}  // namespace safeprio::reports
