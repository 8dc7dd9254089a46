#include "safeprio/reports/color.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace safeprio::reports {
namespace {
constexpr std::array<Color, 8> kSeries{colors::kBlue,          colors::kOrange,  colors::kBluishGreen,
                                       colors::kVermillion,    colors::kSkyBlue, colors::kReddishPurple,
                                       colors::kBlack,         colors::kYellow};
}  // namespace

Color series_color(std::size_t i) { return kSeries[i % kSeries.size()]; }

bool series_dashed(std::size_t i) { return (i / kSeries.size()) % 2 == 1; }

Color lighten(Color c, double amount) {
  const double a = std::clamp(amount, 0.0, 1.0);
  auto mix = [a](std::uint8_t v) {
    return static_cast<std::uint8_t>(std::lround(v + (255.0 - v) * a));
  };
  return {mix(c.r), mix(c.g), mix(c.b)};
}

}  // namespace safeprio::reports
