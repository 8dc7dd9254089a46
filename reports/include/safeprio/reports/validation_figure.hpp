// The figure of `safeprio validate` (docs/ROBUSTNESS.md): the fitness of the
// fresh perturbed rollouts as a histogram, safe and unsafe rollouts stacked,
// and the worst value of each constraint over them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace safeprio::reports {

struct ValidationFigureData {
  std::string title;                       ///< e.g. "rb1_robust: 200 fresh perturbations"
  std::vector<double> fitness;             ///< per sample
  std::vector<bool> safe;                  ///< per sample
  double nominal_fitness = 0.0;            ///< drawn as a reference line
  std::vector<std::string> constraint_names;
  std::vector<double> worst;               ///< per constraint: max over the samples of g (≤ 0 held)
  std::vector<int> violated_samples;       ///< per constraint
};

/// The PNG bytes (1800 × 600): left, the fitness histogram (20 bins);
/// middle, the 12 constraints with the highest worst value, as numbered
/// bars; right, their names, worst values and how many samples violated them.
std::vector<std::uint8_t> validation_figure_png(const ValidationFigureData& data);

}  // namespace safeprio::reports
