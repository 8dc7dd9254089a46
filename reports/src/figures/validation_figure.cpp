#include "safeprio/reports/validation_figure.hpp"

#include "safeprio/reports/figure.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <numeric>

namespace safeprio::reports {
namespace {

void bar(Axes& axes, double x0, double x1, double y0, double y1, Color color, const std::string& label = {}) {
  axes.polygon({x0, x1, x1, x0}, {y0, y0, y1, y1}, color, colors::kBlack, 1.0, label);
}

void fitness_histogram(Axes& axes, const ValidationFigureData& d) {
  axes.title("fitness of the perturbed rollouts").xlabel("fitness phi (higher is better)").ylabel("rollouts");
  std::vector<double> finite;
  for (double f : d.fitness)
    if (std::isfinite(f)) finite.push_back(f);
  if (finite.empty()) {
    axes.message("no finite fitness values");
    return;
  }
  const auto [lo_it, hi_it] = std::minmax_element(finite.begin(), finite.end());
  double lo = *lo_it, hi = *hi_it;
  if (!(hi > lo)) lo -= 0.5 * std::max(1e-6, std::abs(lo)), hi += 0.5 * std::max(1e-6, std::abs(hi));
  constexpr int kBins = 20;
  const double width = (hi - lo) / kBins;
  std::vector<int> safe(kBins, 0), unsafe(kBins, 0);
  for (std::size_t i = 0; i < d.fitness.size(); ++i) {
    if (!std::isfinite(d.fitness[i])) continue;
    const int bin = std::clamp(static_cast<int>((d.fitness[i] - lo) / width), 0, kBins - 1);
    (d.safe[i] ? safe : unsafe)[static_cast<std::size_t>(bin)]++;
  }
  bool safe_labelled = false, unsafe_labelled = false;
  for (int b = 0; b < kBins; ++b) {
    const double x0 = lo + b * width, x1 = x0 + width;
    const int s = safe[static_cast<std::size_t>(b)], u = unsafe[static_cast<std::size_t>(b)];
    if (s > 0) {
      bar(axes, x0, x1, 0, s, colors::kBluishGreen, safe_labelled ? "" : "safe");
      safe_labelled = true;
    }
    if (u > 0) {
      bar(axes, x0, x1, s, s + u, colors::kVermillion, unsafe_labelled ? "" : "unsafe");
      unsafe_labelled = true;
    }
  }
  axes.include_y(0.0);
  if (std::isfinite(d.nominal_fitness)) axes.vline(d.nominal_fitness, {colors::kBlack, 2.0, true, "nominal robot"});
}

void worst_constraints(Axes& axes, const ValidationFigureData& d, std::vector<std::string>& legend) {
  axes.title("worst value of each constraint (g <= 0 holds)").ylabel("max over the rollouts of g");
  std::vector<std::size_t> order(d.worst.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const double wa = std::isnan(d.worst[a]) ? INFINITY : d.worst[a];
    const double wb = std::isnan(d.worst[b]) ? INFINITY : d.worst[b];
    return wa > wb;
  });
  order.resize(std::min<std::size_t>(order.size(), 12));
  if (order.empty()) {
    axes.message("the scenario has no constraints");
    return;
  }
  std::vector<double> positions;
  std::vector<std::string> labels;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const std::size_t c = order[i];
    const double x = static_cast<double>(i + 1);
    const double w = std::isfinite(d.worst[c]) ? d.worst[c] : 0.0;
    bar(axes, x - 0.35, x + 0.35, 0.0, w, w > 0.0 ? colors::kVermillion : colors::kBluishGreen);
    positions.push_back(x);
    labels.push_back(std::to_string(i + 1));
    char value[32];
    std::snprintf(value, sizeof value, "%.4g", d.worst[c]);
    legend.push_back(std::to_string(i + 1) + "  " + d.constraint_names[c] + ": " + value + ", violated in " +
                     std::to_string(d.violated_samples[c]));
  }
  axes.xticks(positions, labels).xlim(0.4, static_cast<double>(order.size()) + 0.6).include_y(0.0);
  axes.xlabel("constraint (numbered as listed on the right)");
  axes.hline(0.0, {colors::kGrey, 1.0, true, {}});
}

}  // namespace

std::vector<std::uint8_t> validation_figure_png(const ValidationFigureData& d) {
  Figure figure(FigureOptions::grid(1800, 600, 1, 3));
  figure.title(d.title);
  int safe = 0;
  for (bool s : d.safe) safe += s ? 1 : 0;
  figure.note("safe rollouts: " + std::to_string(safe) + " of " + std::to_string(d.safe.size()));
  fitness_histogram(figure.at(0, 0), d);
  std::vector<std::string> legend = {"the constraints with the highest worst value:"};
  worst_constraints(figure.at(0, 1), d, legend);
  figure.at(0, 2).text_panel(legend);
  return figure.png();
}

}  // namespace safeprio::reports
