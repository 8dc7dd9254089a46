// Colours of the figures: a colour-blind-safe palette (Okabe & Ito, 2008).
#pragma once

#include <cstddef>
#include <cstdint>

namespace safeprio::reports {

/// 8-bit sRGB colour.
struct Color {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Color&, const Color&) = default;
};

namespace colors {
inline constexpr Color kBlack{0, 0, 0};
inline constexpr Color kWhite{255, 255, 255};
inline constexpr Color kGrey{120, 120, 120};
inline constexpr Color kLightGrey{205, 205, 205};
inline constexpr Color kOrange{230, 159, 0};
inline constexpr Color kSkyBlue{86, 180, 233};
inline constexpr Color kBluishGreen{0, 158, 115};
inline constexpr Color kYellow{240, 228, 66};
inline constexpr Color kBlue{0, 114, 178};
inline constexpr Color kVermillion{213, 94, 0};
inline constexpr Color kReddishPurple{204, 121, 167};
}  // namespace colors

/// Series colour i: the Okabe–Ito hues in an order that keeps neighbours
/// distinct; yellow (weak on white) comes last. Cycles after 8 series — a
/// caller with more series should also vary the line style (see series_dashed).
Color series_color(std::size_t i);
/// True for the second and later cycles through the palette.
bool series_dashed(std::size_t i);

/// c blended towards white by `amount` in [0, 1] (for fills behind data).
Color lighten(Color c, double amount);

}  // namespace safeprio::reports
