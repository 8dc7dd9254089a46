// A small retained-mode plotting layer rendered with OpenCV.
//
// A Figure is a grid of Axes. Plot calls only record what to draw; layout()
// chooses limits, ticks and margins and fixes each Axes' data → pixel Mapping
// (exposed so tests can check where a curve must appear), and png() renders
// and encodes. Rendering is deterministic: the same calls give the same bytes.
#pragma once

#include "safeprio/reports/color.hpp"
#include "safeprio/reports/ticks.hpp"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace safeprio::reports {

enum class Marker { kCircle, kSquare, kTriangle, kDiamond, kCross, kStar };
enum class LegendPlace { kAuto, kUpperRight, kUpperLeft, kLowerLeft, kLowerRight, kOutsideRight, kNone };

struct LineStyle {
  Color color = colors::kBlue;
  double width_px = 2.0;
  bool dashed = false;
  std::string label;  ///< legend entry; empty = none
};

struct MarkerStyle {
  Color color = colors::kBlue;
  Marker shape = Marker::kCircle;
  double size_px = 7.0;  ///< outer diameter
  bool filled = true;
  std::string label;
};

/// Five-number summary of a box plot (Tukey): box from q1 to q3, whiskers to
/// the most extreme data within 1.5 IQR of the box, the rest are outliers.
struct BoxStats {
  double q1 = 0, median = 0, q3 = 0;
  double whisker_lo = 0, whisker_hi = 0;
  std::vector<double> outliers;
  std::size_t n = 0;  ///< finite values used
};

/// Data → pixel transform of one Axes after layout. Pixel coordinates are in
/// the figure image (x right, y down); pixel (i, j) covers [i, i+1) × [j, j+1),
/// so a value maps to the row floor(y_px(v)).
struct Mapping {
  double left_px = 0, top_px = 0, width_px = 1, height_px = 1;  ///< plot area
  Interval x, y;                                                ///< axis limits
  Scale x_scale = Scale::kLinear, y_scale = Scale::kLinear;
  AxisTicks x_ticks, y_ticks;
  double x_px(double x) const;
  double y_px(double y) const;
  bool contains_px(double px, double py) const;
};

class Axes {
 public:
  Axes& title(std::string text);
  Axes& xlabel(std::string text);  ///< include the unit, e.g. "time t (s)"
  Axes& ylabel(std::string text);
  Axes& xscale(Scale s);
  Axes& yscale(Scale s);
  Axes& xlim(double lo, double hi);
  Axes& ylim(double lo, double hi);
  /// Include these values in the automatic limits (e.g. a limit line at ±1).
  Axes& include_y(double y);
  /// Same data units per pixel on both axes (maps, robot views).
  Axes& equal_aspect(bool on = true);
  Axes& legend(LegendPlace place);
  /// Fixed x tick positions with text labels (categories).
  Axes& xticks(std::vector<double> positions, std::vector<std::string> labels);

  /// Polyline; NaN (or a non-positive value on a log axis) breaks the line.
  Axes& line(std::vector<double> xs, std::vector<double> ys, LineStyle style);
  Axes& markers(std::vector<double> xs, std::vector<double> ys, MarkerStyle style);
  /// Shaded region between lo(x) and hi(x), e.g. an interquartile band.
  Axes& band(std::vector<double> xs, std::vector<double> lo, std::vector<double> hi, Color color,
             double opacity = 0.25, std::string label = {});
  Axes& hline(double y, LineStyle style);
  Axes& vline(double x, LineStyle style);
  /// One box per group at x = 1, 2, …, labelled with `names` on the x axis.
  Axes& boxplot(const std::vector<std::vector<double>>& groups, std::vector<std::string> names,
                std::vector<Color> colors = {});
  /// Filled polygon in data coordinates, drawn in call order (painter's order).
  Axes& polygon(std::vector<double> xs, std::vector<double> ys, Color fill,
                std::optional<Color> edge = std::nullopt, double opacity = 1.0, std::string label = {});
  /// Text anchored at its left end, vertically centred on (x, y).
  Axes& text(double x, double y, std::string text, Color color = colors::kBlack);
  /// A note shown in the plot area, e.g. why a panel has no data; the panel
  /// still gets a frame so the reader sees the figure is intentionally empty.
  Axes& message(std::string text);
  /// A panel of text lines without axes (summary pages).
  Axes& text_panel(std::vector<std::string> lines);

  /// Valid after Figure::layout().
  const Mapping& mapping() const { return mapping_; }
  bool has_data() const;

  struct Line { std::vector<double> xs, ys; LineStyle style; };
  struct Markers { std::vector<double> xs, ys; MarkerStyle style; };
  struct Band { std::vector<double> xs, lo, hi; Color color; double opacity; std::string label; };
  struct RefLine { bool horizontal; double value; LineStyle style; };
  struct Box { double x; BoxStats stats; Color color; };
  struct Polygon { std::vector<double> xs, ys; Color fill; std::optional<Color> edge; double opacity; std::string label; };
  struct Text { double x, y; std::string text; Color color; };
  using Item = std::variant<Line, Markers, Band, RefLine, Box, Polygon, Text>;

 private:
  friend class Figure;
  friend struct AxesPainter;
  std::vector<Item> items_;
  std::string title_, xlabel_, ylabel_;
  Scale x_scale_ = Scale::kLinear, y_scale_ = Scale::kLinear;
  std::optional<Interval> x_lim_, y_lim_;
  std::vector<double> y_include_;
  bool equal_aspect_ = false;
  LegendPlace legend_ = LegendPlace::kAuto;
  std::optional<std::pair<std::vector<double>, std::vector<std::string>>> x_categories_;
  std::vector<std::string> messages_;
  std::optional<std::vector<std::string>> text_panel_;
  Mapping mapping_;
  bool legend_outside_ = false;  // decided by layout
};

/// Box-plot statistics of the finite values (linear-interpolation quantiles).
BoxStats box_stats(const std::vector<double>& values);
/// Quantile p ∈ [0, 1] of sorted finite values by linear interpolation
/// between order statistics (Hyndman & Fan type 7); NaN when empty.
double quantile_sorted(const std::vector<double>& sorted, double p);

struct FigureOptions {
  int width_px = 1200;
  int height_px = 800;
  int rows = 1;
  int cols = 1;
  /// TrueType font for antialiased text; OpenCV's Hershey font when the file
  /// is missing or OpenCV was built without freetype.
  std::filesystem::path font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
  int font_px = 15;  ///< tick labels; labels and titles scale from it

  /// Size and grid, defaults otherwise.
  static FigureOptions grid(int width_px, int height_px, int rows = 1, int cols = 1) {
    FigureOptions o;
    o.width_px = width_px;
    o.height_px = height_px;
    o.rows = rows;
    o.cols = cols;
    return o;
  }
};

class Figure {
 public:
  explicit Figure(FigureOptions options = {});
  ~Figure();
  Figure(Figure&&) noexcept;
  Figure& operator=(Figure&&) noexcept;

  /// Panel at (row, col) of the grid; throws std::out_of_range outside it.
  Axes& at(int row, int col);
  Axes& axes(int index) { return at(index / options_.cols, index % options_.cols); }
  int panel_count() const { return options_.rows * options_.cols; }
  Figure& title(std::string text);
  /// A line under the title for what the whole figure lacks (e.g. robot meshes).
  Figure& note(std::string text);
  /// Panels that are left out of the grid (drawn as blank space).
  Figure& hide(int row, int col);

  /// Chooses limits, ticks, margins and legend placement; fixes mappings.
  void layout();
  /// layout() + render + PNG encode.
  std::vector<std::uint8_t> png();
  /// Writes png() to `path`; throws std::runtime_error naming the path on failure.
  void save(const std::filesystem::path& path);

  bool truetype_text() const;
  const FigureOptions& options() const { return options_; }

 private:
  struct Impl;
  int header_height() const;
  FigureOptions options_;
  std::string title_, note_;
  std::vector<Axes> panels_;
  std::vector<bool> hidden_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace safeprio::reports
