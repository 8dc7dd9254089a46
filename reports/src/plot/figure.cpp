// Figure layout (limits, ticks, margins, legend placement) and rendering.
#include "safeprio/reports/figure.hpp"

#include "plot/text_renderer.hpp"

#include "safeprio/optimize/file_output.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace safeprio::reports {
namespace {

constexpr int kShift = 4;  // OpenCV fixed-point bits: 1/16 px precision
constexpr double kOne = 1 << kShift;
constexpr int kPad = 8;
constexpr int kTickLen = 5;
const Color kFrame{60, 60, 60};
const Color kGrid{232, 232, 232};
const Color kText{25, 25, 25};

bool usable(double v, Scale s) { return std::isfinite(v) && (s == Scale::kLinear || v > 0.0); }

struct Bounds {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v, Scale s) {
    if (!usable(v, s)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

int target_ticks(double length_px, double px_per_tick) {
  return std::clamp(static_cast<int>(length_px / px_per_tick), 2, 8);
}

AxisTicks make_ticks(const Bounds& data, const std::optional<Interval>& fixed, Scale scale, int target,
                     bool unicode) {
  Interval d = fixed ? *fixed : (data.empty() ? Interval{scale == Scale::kLog ? 0.1 : 0.0, 1.0}
                                             : Interval{data.lo, data.hi});
  if (scale == Scale::kLog) {
    if (!(d.lo > 0.0)) d.lo = d.hi > 0.0 ? d.hi * 1e-3 : 0.1;
    if (!(d.hi > d.lo)) d.hi = d.lo * 10.0;
    return log_ticks(d, target, !fixed, unicode);
  }
  return linear_ticks(d, target, !fixed, unicode);
}

// Liang–Barsky: clips the segment to the rectangle; false when fully outside.
bool clip_segment(double& x0, double& y0, double& x1, double& y1, double xmin, double ymin, double xmax,
                  double ymax) {
  double t0 = 0.0, t1 = 1.0;
  const double dx = x1 - x0, dy = y1 - y0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {x0 - xmin, xmax - x0, y0 - ymin, ymax - y0};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0.0) t0 = std::max(t0, r);
    else t1 = std::min(t1, r);
    if (t0 > t1) return false;
  }
  const double nx0 = x0 + t0 * dx, ny0 = y0 + t0 * dy;
  x1 = x0 + t1 * dx;
  y1 = y0 + t1 * dy;
  x0 = nx0;
  y0 = ny0;
  return true;
}

cv::Point fixed_point(double x, double y) {
  // Mapping coordinates put pixel i on [i, i+1); OpenCV puts it at integer i.
  return {static_cast<int>(std::lround((x - 0.5) * kOne)), static_cast<int>(std::lround((y - 0.5) * kOne))};
}

std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (true) {
    const auto nl = s.find('\n', start);
    lines.push_back(s.substr(start, nl == std::string::npos ? std::string::npos : nl - start));
    if (nl == std::string::npos) return lines;
    start = nl + 1;
  }
}

std::vector<std::string> wrap(const TextRenderer& text, const std::string& s, int px, int width) {
  std::vector<std::string> lines;
  std::string current;
  std::size_t i = 0;
  while (i < s.size()) {
    std::size_t j = s.find(' ', i);
    if (j == std::string::npos) j = s.size();
    const std::string word = s.substr(i, j - i);
    const std::string trial = current.empty() ? word : current + " " + word;
    if (!current.empty() && text.measure(trial, px).width > width) {
      lines.push_back(current);
      current = word;
    } else {
      current = trial;
    }
    i = j + 1;
  }
  if (!current.empty()) lines.push_back(current);
  return lines;
}

struct LegendEntry {
  enum Kind { kLine, kMarker, kPatch };
  Kind kind = kLine;
  std::string label;
  LineStyle line{};
  MarkerStyle marker{};
  Color patch{};
};

std::vector<LegendEntry> legend_entries(const std::vector<Axes::Item>& items) {
  std::vector<LegendEntry> out;
  for (const auto& item : items) {
    LegendEntry e;
    if (const auto* l = std::get_if<Axes::Line>(&item)) {
      e.line = l->style;
      e.label = l->style.label;
    } else if (const auto* r = std::get_if<Axes::RefLine>(&item)) {
      e.line = r->style;
      e.label = r->style.label;
    } else if (const auto* m = std::get_if<Axes::Markers>(&item)) {
      e.kind = LegendEntry::kMarker;
      e.marker = m->style;
      e.label = m->style.label;
    } else if (const auto* b = std::get_if<Axes::Band>(&item)) {
      e.kind = LegendEntry::kPatch;
      e.patch = lighten(b->color, 1.0 - b->opacity);
      e.label = b->label;
    } else if (const auto* p = std::get_if<Axes::Polygon>(&item)) {
      e.kind = LegendEntry::kPatch;
      e.patch = p->fill;
      e.label = p->label;
    }
    if (!e.label.empty()) out.push_back(std::move(e));
  }
  return out;
}

// Segment a→b in the image's own pixel coordinates, clipped a little outside
// it; `phase` carries the dash pattern across the vertices of a polyline.
void styled_segment(cv::Mat& img, cv::Point2d a, cv::Point2d b, const LineStyle& style, double& phase) {
  if (!clip_segment(a.x, a.y, b.x, b.y, -4.0, -4.0, img.cols + 4.0, img.rows + 4.0)) return;
  const int thickness = std::max(1, static_cast<int>(std::lround(style.width_px)));
  const cv::Scalar color = to_scalar(style.color);
  if (!style.dashed) {
    cv::line(img, fixed_point(a.x, a.y), fixed_point(b.x, b.y), color, thickness, cv::LINE_AA, kShift);
    return;
  }
  constexpr double kOn = 9.0, kOff = 6.0;
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  double s = 0.0;
  while (s < len) {
    const double pos = std::fmod(phase, kOn + kOff);
    const bool on = pos < kOn;
    const double step = std::min(len - s, on ? kOn - pos : kOn + kOff - pos);
    if (on) {
      const cv::Point2d p = a + (b - a) * (s / len), q = a + (b - a) * ((s + step) / len);
      cv::line(img, fixed_point(p.x, p.y), fixed_point(q.x, q.y), color, thickness, cv::LINE_AA, kShift);
    }
    s += step;
    phase += step;
  }
}

}  // namespace

struct Figure::Impl {
  explicit Impl(const std::filesystem::path& font) : text(font) {}
  TextRenderer text;
};

// Draws one Axes into the figure image; all geometry comes from its Mapping.
struct AxesPainter {
  const Axes& ax;
  const TextRenderer& text;
  int font_px;
  cv::Mat& image;

  const Mapping& m() const { return ax.mapping_; }
  int tick_px() const { return font_px; }
  int label_px() const { return font_px + 2; }
  int title_px() const { return font_px + 3; }
  int legend_px() const { return font_px - 1; }
  int sample_w() const { return 30; }

  cv::Size legend_size() const {
    const auto entries = legend_entries(ax.items_);
    if (entries.empty() || ax.legend_ == LegendPlace::kNone) return {0, 0};
    int w = 0;
    for (const auto& e : entries) w = std::max(w, text.measure(e.label, legend_px()).width);
    const int row = text.measure("Ag", legend_px()).height;
    return {w + sample_w() + 3 * 6, static_cast<int>(entries.size()) * row + 2 * 5};
  }

  // Pixel positions of the data, for choosing where the legend covers least.
  std::vector<cv::Point2d> data_samples() const {
    std::vector<cv::Point2d> pts;
    auto add_polyline = [&](const std::vector<double>& xs, const std::vector<double>& ys) {
      for (std::size_t i = 0; i < xs.size(); ++i) {
        if (!usable(xs[i], m().x_scale) || !usable(ys[i], m().y_scale)) continue;
        const cv::Point2d p(m().x_px(xs[i]), m().y_px(ys[i]));
        if (i > 0 && usable(xs[i - 1], m().x_scale) && usable(ys[i - 1], m().y_scale)) {
          const cv::Point2d q(m().x_px(xs[i - 1]), m().y_px(ys[i - 1]));
          const int n = std::min(200, static_cast<int>(cv::norm(p - q) / 4.0));
          for (int k = 1; k < n; ++k) pts.push_back(q + (p - q) * (static_cast<double>(k) / n));
        }
        pts.push_back(p);
      }
    };
    for (const auto& item : ax.items_) {
      if (const auto* l = std::get_if<Axes::Line>(&item)) add_polyline(l->xs, l->ys);
      if (const auto* mk = std::get_if<Axes::Markers>(&item)) add_polyline(mk->xs, mk->ys);
      if (const auto* b = std::get_if<Axes::Band>(&item)) {
        add_polyline(b->xs, b->lo);
        add_polyline(b->xs, b->hi);
      }
      if (const auto* p = std::get_if<Axes::Polygon>(&item)) add_polyline(p->xs, p->ys);
      if (const auto* r = std::get_if<Axes::RefLine>(&item)) {
        if (r->horizontal) add_polyline({m().x.lo, m().x.hi}, {r->value, r->value});
        else add_polyline({r->value, r->value}, {m().y.lo, m().y.hi});
      }
      if (const auto* bx = std::get_if<Axes::Box>(&item)) {
        for (double y : {bx->stats.whisker_lo, bx->stats.q1, bx->stats.median, bx->stats.q3, bx->stats.whisker_hi}) {
          if (usable(y, m().y_scale)) pts.emplace_back(m().x_px(bx->x), m().y_px(y));
        }
      }
    }
    return pts;
  }

  cv::Rect legend_rect(LegendPlace place, cv::Size size) const {
    const int l = static_cast<int>(m().left_px), t = static_cast<int>(m().top_px);
    const int r = l + static_cast<int>(m().width_px), b = t + static_cast<int>(m().height_px);
    switch (place) {
      case LegendPlace::kUpperLeft: return {l + kPad, t + kPad, size.width, size.height};
      case LegendPlace::kLowerLeft: return {l + kPad, b - kPad - size.height, size.width, size.height};
      case LegendPlace::kLowerRight: return {r - kPad - size.width, b - kPad - size.height, size.width, size.height};
      case LegendPlace::kOutsideRight: return {r + kPad, t, size.width, size.height};
      default: return {r - kPad - size.width, t + kPad, size.width, size.height};
    }
  }

  // The inside corner covering the fewest data samples, and that count.
  std::pair<LegendPlace, std::size_t> best_corner(cv::Size size) const {
    const auto pts = data_samples();
    std::pair<LegendPlace, std::size_t> best{LegendPlace::kUpperRight, std::numeric_limits<std::size_t>::max()};
    for (LegendPlace p : {LegendPlace::kUpperRight, LegendPlace::kUpperLeft, LegendPlace::kLowerRight,
                          LegendPlace::kLowerLeft}) {
      const cv::Rect r = legend_rect(p, size);
      const cv::Rect2d grown(r.x - 3.0, r.y - 3.0, r.width + 6.0, r.height + 6.0);
      const auto n = static_cast<std::size_t>(
          std::count_if(pts.begin(), pts.end(), [&](const cv::Point2d& q) { return grown.contains(q); }));
      if (n < best.second) best = {p, n};
    }
    return best;
  }

  // --- data ---------------------------------------------------------------

  cv::Rect plot_rect() const {
    return {static_cast<int>(m().left_px), static_cast<int>(m().top_px), static_cast<int>(m().width_px),
            static_cast<int>(m().height_px)};
  }

  // Polyline in figure pixels; NaN / non-positive-on-log samples break it.
  void polyline(cv::Mat& roi, const std::vector<double>& xs, const std::vector<double>& ys,
                const LineStyle& style) const {
    double phase = 0.0;
    for (std::size_t i = 1; i < xs.size(); ++i) {
      if (!usable(xs[i - 1], m().x_scale) || !usable(ys[i - 1], m().y_scale) || !usable(xs[i], m().x_scale) ||
          !usable(ys[i], m().y_scale)) {
        continue;
      }
      styled_segment(roi, {m().x_px(xs[i - 1]) - m().left_px, m().y_px(ys[i - 1]) - m().top_px},
                     {m().x_px(xs[i]) - m().left_px, m().y_px(ys[i]) - m().top_px}, style, phase);
    }
  }

  static void marker_at(cv::Mat& img, cv::Point2d local, const MarkerStyle& s) {
    const double r = s.size_px / 2.0;
    const cv::Scalar col = to_scalar(s.color);
    const int fill = s.filled ? cv::FILLED : 2;
    auto poly = [&](std::initializer_list<cv::Point2d> offsets) {
      std::vector<cv::Point> pts;
      for (const auto& o : offsets) pts.push_back(fixed_point(local.x + o.x, local.y + o.y));
      if (s.filled) cv::fillConvexPoly(img, pts, col, cv::LINE_AA, kShift);
      else cv::polylines(img, pts, true, col, 2, cv::LINE_AA, kShift);
    };
    switch (s.shape) {
      case Marker::kCircle:
        cv::circle(img, fixed_point(local.x, local.y), static_cast<int>(std::lround(r * kOne)), col, fill, cv::LINE_AA,
                   kShift);
        break;
      case Marker::kSquare: poly({{-r, -r}, {r, -r}, {r, r}, {-r, r}}); break;
      case Marker::kDiamond: poly({{0, -1.3 * r}, {1.3 * r, 0}, {0, 1.3 * r}, {-1.3 * r, 0}}); break;
      case Marker::kTriangle: poly({{0, -1.2 * r}, {1.1 * r, 0.8 * r}, {-1.1 * r, 0.8 * r}}); break;
      case Marker::kCross:
      case Marker::kStar: {
        const int t = 2;
        cv::line(img, fixed_point(local.x - r, local.y - r), fixed_point(local.x + r, local.y + r), col, t, cv::LINE_AA, kShift);
        cv::line(img, fixed_point(local.x - r, local.y + r), fixed_point(local.x + r, local.y - r), col, t, cv::LINE_AA, kShift);
        if (s.shape == Marker::kStar) {
          cv::line(img, fixed_point(local.x - 1.3 * r, local.y), fixed_point(local.x + 1.3 * r, local.y), col, t, cv::LINE_AA, kShift);
          cv::line(img, fixed_point(local.x, local.y - 1.3 * r), fixed_point(local.x, local.y + 1.3 * r), col, t, cv::LINE_AA, kShift);
        }
        break;
      }
    }
  }

  void fill_polygon(cv::Mat& roi, const std::vector<cv::Point2d>& pts_px, Color fill, double opacity,
                    const std::optional<Color>& edge) const {
    if (pts_px.size() < 3) return;
    std::vector<cv::Point> pts;
    pts.reserve(pts_px.size());
    for (const auto& p : pts_px) {
      const double x = std::clamp(p.x - m().left_px, -1e4, 1e4), y = std::clamp(p.y - m().top_px, -1e4, 1e4);
      pts.push_back(fixed_point(x, y));
    }
    const std::vector<std::vector<cv::Point>> contours{pts};
    if (opacity >= 1.0) {
      cv::fillPoly(roi, contours, to_scalar(fill), cv::LINE_AA, kShift);
    } else if (opacity > 0.0) {
      // Blend only the polygon's bounding box: filmstrips draw thousands of these.
      const cv::Rect box = (cv::boundingRect(pts) & cv::Rect(0, 0, roi.cols << kShift, roi.rows << kShift));
      const cv::Rect px(box.x >> kShift, box.y >> kShift, (box.width >> kShift) + 3, (box.height >> kShift) + 3);
      const cv::Rect clipped = px & cv::Rect(0, 0, roi.cols, roi.rows);
      if (clipped.empty()) return;
      cv::Mat target = roi(clipped);
      cv::Mat layer = target.clone();
      std::vector<cv::Point> shifted;
      shifted.reserve(pts.size());
      for (const auto& p : pts) shifted.emplace_back(p.x - (clipped.x << kShift), p.y - (clipped.y << kShift));
      cv::fillPoly(layer, std::vector<std::vector<cv::Point>>{shifted}, to_scalar(fill), cv::LINE_AA, kShift);
      cv::addWeighted(layer, opacity, target, 1.0 - opacity, 0.0, target);
    }
    if (edge) cv::polylines(roi, contours, true, to_scalar(*edge), 1, cv::LINE_AA, kShift);
  }

  void draw_band(cv::Mat& roi, const Axes::Band& b) const {
    // One polygon per run of usable samples: gaps (NaN) stay unshaded.
    std::size_t i = 0;
    const auto ok = [&](std::size_t k) {
      return usable(b.xs[k], m().x_scale) && usable(b.lo[k], m().y_scale) && usable(b.hi[k], m().y_scale);
    };
    while (i < b.xs.size()) {
      while (i < b.xs.size() && !ok(i)) ++i;
      std::size_t j = i;
      while (j < b.xs.size() && ok(j)) ++j;
      if (j - i >= 2) {
        std::vector<cv::Point2d> pts;
        for (std::size_t k = i; k < j; ++k) pts.emplace_back(m().x_px(b.xs[k]), m().y_px(b.hi[k]));
        for (std::size_t k = j; k-- > i;) pts.emplace_back(m().x_px(b.xs[k]), m().y_px(b.lo[k]));
        fill_polygon(roi, pts, b.color, b.opacity, std::nullopt);
      }
      i = j;
    }
  }

  void draw_box(cv::Mat& roi, const Axes::Box& b) const {
    const auto& s = b.stats;
    const double half = 0.25;  // box half width in category units
    const double xl = m().x_px(b.x - half) - m().left_px, xr = m().x_px(b.x + half) - m().left_px;
    const double xc = m().x_px(b.x) - m().left_px;
    auto y = [&](double v) { return m().y_px(v) - m().top_px; };
    const Color edge = b.color;
    if (usable(s.q1, m().y_scale) && usable(s.q3, m().y_scale)) {
      const double top = y(s.q3), bottom = y(s.q1);
      const std::vector<cv::Point> rect{fixed_point(xl, top), fixed_point(xr, top), fixed_point(xr, bottom),
                                        fixed_point(xl, bottom)};
      cv::fillConvexPoly(roi, rect, to_scalar(lighten(b.color, 0.6)), cv::LINE_AA, kShift);
      cv::polylines(roi, std::vector<std::vector<cv::Point>>{rect}, true, to_scalar(edge), 2, cv::LINE_AA, kShift);
      for (auto [from, to] : {std::pair{s.q3, s.whisker_hi}, std::pair{s.q1, s.whisker_lo}}) {
        if (!usable(to, m().y_scale) || to == from) continue;
        cv::line(roi, fixed_point(xc, y(from)), fixed_point(xc, y(to)), to_scalar(edge), 2, cv::LINE_AA, kShift);
        const double cap = (xr - xl) * 0.25;
        cv::line(roi, fixed_point(xc - cap, y(to)), fixed_point(xc + cap, y(to)), to_scalar(edge), 2, cv::LINE_AA, kShift);
      }
    }
    if (usable(s.median, m().y_scale)) {
      cv::line(roi, fixed_point(xl, y(s.median)), fixed_point(xr, y(s.median)), to_scalar(colors::kBlack), 3,
               cv::LINE_AA, kShift);
    }
    const MarkerStyle outlier{edge, Marker::kCircle, 7.0, false, {}};
    for (double v : s.outliers) {
      if (usable(v, m().y_scale) && m().contains_px(m().x_px(b.x), m().y_px(v))) {
        marker_at(image, {m().x_px(b.x), m().y_px(v)}, outlier);
      }
    }
  }

  void draw_items(cv::Mat& roi) const {
    for (const auto& item : ax.items_) {
      if (const auto* l = std::get_if<Axes::Line>(&item)) {
        polyline(roi, l->xs, l->ys, l->style);
      } else if (const auto* mk = std::get_if<Axes::Markers>(&item)) {
        // Markers on the limits stay whole: clipped by centre, not by outline.
        for (std::size_t i = 0; i < mk->xs.size(); ++i) {
          if (!usable(mk->xs[i], m().x_scale) || !usable(mk->ys[i], m().y_scale)) continue;
          const cv::Point2d c(m().x_px(mk->xs[i]), m().y_px(mk->ys[i]));
          if (m().contains_px(c.x, c.y)) marker_at(image, c, mk->style);
        }
      } else if (const auto* b = std::get_if<Axes::Band>(&item)) {
        draw_band(roi, *b);
      } else if (const auto* r = std::get_if<Axes::RefLine>(&item)) {
        const Scale s = r->horizontal ? m().y_scale : m().x_scale;
        if (!usable(r->value, s)) continue;
        if (r->horizontal) {
          polyline(roi, {m().x.lo, m().x.hi}, {r->value, r->value}, r->style);
        } else {
          polyline(roi, {r->value, r->value}, {m().y.lo, m().y.hi}, r->style);
        }
      } else if (const auto* bx = std::get_if<Axes::Box>(&item)) {
        draw_box(roi, *bx);
      } else if (const auto* p = std::get_if<Axes::Polygon>(&item)) {
        std::vector<cv::Point2d> pts;
        for (std::size_t i = 0; i < p->xs.size(); ++i) {
          if (usable(p->xs[i], m().x_scale) && usable(p->ys[i], m().y_scale)) {
            pts.emplace_back(m().x_px(p->xs[i]), m().y_px(p->ys[i]));
          }
        }
        fill_polygon(roi, pts, p->fill, p->opacity, p->edge);
      } else if (const auto* t = std::get_if<Axes::Text>(&item)) {
        if (!usable(t->x, m().x_scale) || !usable(t->y, m().y_scale)) continue;
        const cv::Size s = text.measure(t->text, legend_px());
        int x = static_cast<int>(m().x_px(t->x) - m().left_px);
        const int y = static_cast<int>(m().y_px(t->y) - m().top_px) - s.height / 2;
        if (x + s.width > roi.cols) {
          // Would be cut at the frame: put it on the left of its anchor instead.
          const std::string trimmed = t->text.substr(std::min(t->text.find_first_not_of(' '), t->text.size()));
          const int w = text.measure(trimmed, legend_px()).width;
          text.draw(roi, trimmed, {std::max(0, x - w - 12), y}, legend_px(), t->color);
        } else {
          text.draw(roi, t->text, {x, y}, legend_px(), t->color);
        }
      }
    }
  }

  // --- decorations ----------------------------------------------------------

  void draw_legend() const {
    const auto entries = legend_entries(ax.items_);
    const cv::Size size = legend_size();
    if (entries.empty() || size.width == 0) return;
    LegendPlace place = ax.legend_;
    if (ax.legend_outside_) place = LegendPlace::kOutsideRight;
    else if (place == LegendPlace::kAuto) place = best_corner(size).first;
    const cv::Rect r = legend_rect(place, size);
    cv::rectangle(image, r, to_scalar(colors::kWhite), cv::FILLED);
    cv::rectangle(image, r, to_scalar(colors::kLightGrey), 1);
    const int row = text.measure("Ag", legend_px()).height;
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const auto& e = entries[i];
      const int y_top = r.y + 5 + static_cast<int>(i) * row;
      const double yc = y_top + row / 2.0;
      const double x0 = r.x + 6.0, x1 = x0 + sample_w();
      switch (e.kind) {
        case LegendEntry::kLine: {
          LineStyle st = e.line;
          st.width_px = std::max(2.0, st.width_px);
          double phase = 0.0;
          styled_segment(image, {x0, yc}, {x1, yc}, st, phase);
          break;
        }
        case LegendEntry::kMarker: marker_at(image, {(x0 + x1) / 2.0, yc}, e.marker); break;
        case LegendEntry::kPatch:
          cv::rectangle(image, cv::Rect(static_cast<int>(x0), y_top + 3, sample_w(), row - 6), to_scalar(e.patch),
                        cv::FILLED);
          break;
      }
      text.draw(image, e.label, {static_cast<int>(x1) + 6, y_top}, legend_px(), kText);
    }
  }

  void draw_frame_and_ticks() const {
    const cv::Rect pr = plot_rect();
    const cv::Scalar frame = to_scalar(kFrame);
    const int th = text.measure("0", tick_px()).height;
    const bool vertical_x = x_labels_vertical();
    const auto& xt = m().x_ticks;
    for (std::size_t i = 0; i < xt.values.size(); ++i) {
      const int x = static_cast<int>(std::floor(m().x_px(xt.values[i])));
      if (x < pr.x - 1 || x > pr.x + pr.width + 1) continue;
      cv::line(image, {x, pr.y + pr.height}, {x, pr.y + pr.height + kTickLen}, frame, 1);
      const auto lines = split_lines(xt.labels[i]);
      for (std::size_t k = 0; k < lines.size(); ++k) {
        const cv::Size s = text.measure(lines[k], tick_px());
        if (vertical_x) {
          text.draw(image, lines[k], {x - s.height / 2 + static_cast<int>(k) * s.height, pr.y + pr.height + kTickLen + 3},
                    tick_px(), kText, true);
        } else {
          text.draw(image, lines[k], {x - s.width / 2, pr.y + pr.height + kTickLen + 2 + static_cast<int>(k) * th},
                    tick_px(), kText);
        }
      }
    }
    for (double v : xt.minor) {
      const int x = static_cast<int>(std::floor(m().x_px(v)));
      cv::line(image, {x, pr.y + pr.height}, {x, pr.y + pr.height + kTickLen / 2 + 1}, frame, 1);
    }
    const auto& yt = m().y_ticks;
    for (std::size_t i = 0; i < yt.values.size(); ++i) {
      const int y = static_cast<int>(std::floor(m().y_px(yt.values[i])));
      if (y < pr.y - 1 || y > pr.y + pr.height + 1) continue;
      cv::line(image, {pr.x - kTickLen, y}, {pr.x - 1, y}, frame, 1);
      const cv::Size s = text.measure(yt.labels[i], tick_px());
      text.draw(image, yt.labels[i], {pr.x - kTickLen - 4 - s.width, y - th / 2}, tick_px(), kText);
    }
    for (double v : yt.minor) {
      const int y = static_cast<int>(std::floor(m().y_px(v)));
      cv::line(image, {pr.x - kTickLen / 2 - 1, y}, {pr.x - 1, y}, frame, 1);
    }
    cv::rectangle(image, cv::Rect(pr.x - 1, pr.y - 1, pr.width + 2, pr.height + 2), frame, 1);
  }

  bool x_labels_vertical() const { return needs_vertical_x_labels(ax, text, font_px); }

  static bool needs_vertical_x_labels(const Axes& a, const TextRenderer& text, int font_px) {
    if (!a.x_categories_) return false;
    const auto& labels = a.mapping_.x_ticks.labels;
    if (labels.size() < 2) return false;
    const double spacing = a.mapping_.width_px / std::max<std::size_t>(1, labels.size());
    int widest = 0;
    for (const auto& label : labels) {
      for (const auto& l : split_lines(label)) widest = std::max(widest, text.measure(l, font_px).width);
    }
    return widest > 0.92 * spacing;
  }

  void draw_grid(cv::Mat& roi) const {
    for (double v : m().x_ticks.values) {
      const int x = static_cast<int>(std::floor(m().x_px(v) - m().left_px));
      if (x > 0 && x < roi.cols - 1 && !ax.x_categories_) cv::line(roi, {x, 0}, {x, roi.rows - 1}, to_scalar(kGrid), 1);
    }
    for (double v : m().y_ticks.values) {
      const int y = static_cast<int>(std::floor(m().y_px(v) - m().top_px));
      if (y > 0 && y < roi.rows - 1) cv::line(roi, {0, y}, {roi.cols - 1, y}, to_scalar(kGrid), 1);
    }
  }

  void draw_labels(const cv::Rect& cell) const {
    const cv::Rect pr = plot_rect();
    if (!ax.title_.empty()) {
      const cv::Size s = text.measure(ax.title_, title_px());
      const int x = std::clamp(pr.x + pr.width / 2 - s.width / 2, cell.x + 2, std::max(cell.x + 2, cell.x + cell.width - s.width - 2));
      text.draw(image, ax.title_, {x, cell.y + kPad / 2}, title_px(), kText);
    }
    if (!ax.xlabel_.empty()) {
      const cv::Size s = text.measure(ax.xlabel_, label_px());
      text.draw(image, ax.xlabel_, {pr.x + pr.width / 2 - s.width / 2, cell.y + cell.height - s.height - kPad / 2},
                label_px(), kText);
    }
    if (!ax.ylabel_.empty()) {
      const cv::Size s = text.measure(ax.ylabel_, label_px());
      const int y = std::max(cell.y, pr.y + pr.height / 2 - s.width / 2);
      text.draw(image, ax.ylabel_, {cell.x + kPad / 2, y}, label_px(), kText, true);
    }
  }

  void draw_messages() const {
    if (ax.messages_.empty()) return;
    const cv::Rect pr = plot_rect();
    std::vector<std::string> lines;
    for (const auto& msg : ax.messages_) {
      for (auto& l : wrap(text, msg, label_px(), pr.width - 4 * kPad)) lines.push_back(std::move(l));
    }
    const int row = text.measure("Ag", label_px()).height;
    const int total = static_cast<int>(lines.size()) * row;
    int widest = 0;
    for (const auto& l : lines) widest = std::max(widest, text.measure(l, label_px()).width);
    // Centred when the panel has no data, at the top otherwise.
    const int y0 = ax.has_data() ? pr.y + kPad : pr.y + pr.height / 2 - total / 2;
    const cv::Rect box(pr.x + pr.width / 2 - widest / 2 - kPad, y0 - kPad / 2, widest + 2 * kPad, total + kPad);
    cv::rectangle(image, box & pr, to_scalar(Color{255, 246, 230}), cv::FILLED);
    cv::rectangle(image, box & pr, to_scalar(colors::kVermillion), 1);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const cv::Size s = text.measure(lines[i], label_px());
      text.draw(image, lines[i], {pr.x + pr.width / 2 - s.width / 2, y0 + static_cast<int>(i) * row}, label_px(),
                Color{120, 40, 0});
    }
  }

  void draw_text_panel(const cv::Rect& cell) const {
    int y = cell.y + kPad;
    bool first = true;
    for (const auto& line : *ax.text_panel_) {
      const int px = first ? title_px() + 3 : label_px() + 1;
      for (const auto& l : wrap(text, line, px, cell.width - 2 * kPad)) {
        text.draw(image, l, {cell.x + 2 * kPad, y}, px, kText);
        y += text.measure(l, px).height + 4;
      }
      y += first ? 6 : 0;
      first = false;
    }
  }

  void draw(const cv::Rect& cell) const {
    if (ax.text_panel_) {
      draw_text_panel(cell);
      return;
    }
    const cv::Rect pr = plot_rect() & cv::Rect(0, 0, image.cols, image.rows);
    if (pr.width <= 2 || pr.height <= 2) return;
    cv::Mat roi = image(pr);
    if (!ax.has_data() && !ax.messages_.empty()) {
      // Ticks of made-up limits would mislead: frame, labels and the message only.
      cv::rectangle(image, cv::Rect(pr.x - 1, pr.y - 1, pr.width + 2, pr.height + 2), to_scalar(kFrame), 1);
      draw_labels(cell);
      draw_messages();
      return;
    }
    draw_grid(roi);
    draw_items(roi);
    draw_frame_and_ticks();
    draw_labels(cell);
    draw_legend();
    draw_messages();
  }
};

Figure::Figure(FigureOptions options)
    : options_(std::move(options)),
      panels_(static_cast<std::size_t>(std::max(1, options_.rows) * std::max(1, options_.cols))),
      hidden_(panels_.size(), false),
      impl_(std::make_unique<Impl>(options_.font)) {
  if (options_.rows < 1 || options_.cols < 1 || options_.width_px < 50 || options_.height_px < 50) {
    throw std::invalid_argument("Figure: expected at least 1×1 panels and 50×50 px");
  }
}

Figure::~Figure() = default;
Figure::Figure(Figure&&) noexcept = default;
Figure& Figure::operator=(Figure&&) noexcept = default;

Axes& Figure::at(int row, int col) {
  if (row < 0 || row >= options_.rows || col < 0 || col >= options_.cols) {
    throw std::out_of_range("Figure::at: panel (" + std::to_string(row) + ", " + std::to_string(col) +
                            ") outside the " + std::to_string(options_.rows) + "×" + std::to_string(options_.cols) +
                            " grid");
  }
  return panels_[static_cast<std::size_t>(row * options_.cols + col)];
}

Figure& Figure::title(std::string text) {
  title_ = std::move(text);
  return *this;
}

Figure& Figure::note(std::string text) {
  note_ = std::move(text);
  return *this;
}

int Figure::header_height() const {
  const TextRenderer& text = impl_->text;
  int h = title_.empty() ? 0 : text.measure(title_, options_.font_px + 7).height + kPad;
  if (!note_.empty()) h += text.measure(note_, options_.font_px + 1).height + kPad / 2;
  return h;
}

Figure& Figure::hide(int row, int col) {
  at(row, col);
  hidden_[static_cast<std::size_t>(row * options_.cols + col)] = true;
  return *this;
}

bool Figure::truetype_text() const { return impl_->text.truetype(); }

namespace {

struct DataBounds {
  Bounds x, y;
};

DataBounds data_bounds(const std::vector<Axes::Item>& items, Scale xs, Scale ys,
                       const std::vector<double>& y_include) {
  DataBounds b;
  auto add_all = [](Bounds& bounds, const std::vector<double>& v, Scale s) {
    for (double d : v) bounds.add(d, s);
  };
  for (const auto& item : items) {
    if (const auto* l = std::get_if<Axes::Line>(&item)) {
      for (std::size_t i = 0; i < l->xs.size(); ++i) {
        if (usable(l->xs[i], xs) && usable(l->ys[i], ys)) {
          b.x.add(l->xs[i], xs);
          b.y.add(l->ys[i], ys);
        }
      }
    } else if (const auto* m = std::get_if<Axes::Markers>(&item)) {
      for (std::size_t i = 0; i < m->xs.size(); ++i) {
        if (usable(m->xs[i], xs) && usable(m->ys[i], ys)) {
          b.x.add(m->xs[i], xs);
          b.y.add(m->ys[i], ys);
        }
      }
    } else if (const auto* band = std::get_if<Axes::Band>(&item)) {
      add_all(b.x, band->xs, xs);
      add_all(b.y, band->lo, ys);
      add_all(b.y, band->hi, ys);
    } else if (const auto* r = std::get_if<Axes::RefLine>(&item)) {
      (r->horizontal ? b.y : b.x).add(r->value, r->horizontal ? ys : xs);
    } else if (const auto* box = std::get_if<Axes::Box>(&item)) {
      b.x.add(box->x, xs);
      b.y.add(box->stats.whisker_lo, ys);
      b.y.add(box->stats.whisker_hi, ys);
      add_all(b.y, box->stats.outliers, ys);
    } else if (const auto* p = std::get_if<Axes::Polygon>(&item)) {
      add_all(b.x, p->xs, xs);
      add_all(b.y, p->ys, ys);
    } else if (const auto* t = std::get_if<Axes::Text>(&item)) {
      b.x.add(t->x, xs);
      b.y.add(t->y, ys);
    }
  }
  if (!b.y.empty()) add_all(b.y, y_include, ys);
  return b;
}

// Data (or a limit line) lying on the frame is hard to see: give it a few
// percent of room. The ticks stay where they are, so they still cover the data.
void pad_touching_limits(Interval& limits, const Bounds& data, Scale scale) {
  auto f = [scale](double v) { return scale == Scale::kLog ? std::log10(v) : v; };
  auto inv = [scale](double v) { return scale == Scale::kLog ? std::pow(10.0, v) : v; };
  const double lo = f(limits.lo), hi = f(limits.hi), span = hi - lo;
  if (!(span > 0)) return;
  double new_lo = lo, new_hi = hi;
  if (f(data.hi) > hi - 0.015 * span) new_hi = hi + 0.04 * span;
  if (f(data.lo) < lo + 0.015 * span) new_lo = lo - 0.04 * span;
  limits = {inv(new_lo), inv(new_hi)};
}

int widest_label(const TextRenderer& text, const AxisTicks& t, int px) {
  int w = 0;
  for (const auto& label : t.labels) {
    for (const auto& l : split_lines(label)) w = std::max(w, text.measure(l, px).width);
  }
  return w;
}

int max_lines(const AxisTicks& t) {
  int n = 1;
  for (const auto& l : t.labels) n = std::max(n, static_cast<int>(split_lines(l).size()));
  return n;
}

// Breaks a category name after '-', '_' or ' ' so each line fits `width` px
// ("cmaes11-" / "constrained"); a single unbreakable word stays whole.
std::string wrap_category(const TextRenderer& text, const std::string& label, int px, double width) {
  if (text.measure(label, px).width <= width) return label;
  std::vector<std::string> parts;
  std::string cur;
  for (char c : label) {
    cur += c;
    if (c == '-' || c == '_' || c == ' ') {
      parts.push_back(cur);
      cur.clear();
    }
  }
  if (!cur.empty()) parts.push_back(cur);
  std::string out, line;
  for (const auto& p : parts) {
    if (!line.empty() && text.measure(line + p, px).width > width) {
      out += (out.empty() ? "" : "\n") + line;
      line.clear();
    }
    line += p;
  }
  if (!line.empty()) out += (out.empty() ? "" : "\n") + line;
  return out;
}

}  // namespace

void Figure::layout() {
  const TextRenderer& text = impl_->text;
  const bool unicode = text.truetype();
  const int title_h = header_height();
  const double cell_w = static_cast<double>(options_.width_px) / options_.cols;
  const double cell_h = static_cast<double>(options_.height_px - title_h) / options_.rows;
  for (int r = 0; r < options_.rows; ++r) {
    for (int c = 0; c < options_.cols; ++c) {
      Axes& ax = at(r, c);
      const int cx = static_cast<int>(std::lround(c * cell_w)), cy = title_h + static_cast<int>(std::lround(r * cell_h));
      const int cw = static_cast<int>(std::lround((c + 1) * cell_w)) - cx;
      const int ch = title_h + static_cast<int>(std::lround((r + 1) * cell_h)) - cy;
      const DataBounds bounds = data_bounds(ax.items_, ax.x_scale_, ax.y_scale_, ax.y_include_);
      cv::Mat no_image;  // layout only measures
      AxesPainter painter{ax, text, options_.font_px, no_image};

      // Two passes: the right margin depends on whether the legend must go
      // outside, which depends on the data's pixel positions.
      ax.legend_outside_ = ax.legend_ == LegendPlace::kOutsideRight;
      for (int pass = 0; pass < 2; ++pass) {
        const int tick_h = text.measure("0", options_.font_px).height;
        const int label_h = text.measure("Ag", options_.font_px + 2).height;
        const int top = kPad / 2 + (ax.title_.empty() ? kPad : text.measure(ax.title_, options_.font_px + 3).height + kPad);
        int right = kPad + 12;
        if (ax.legend_outside_) right += painter.legend_size().width + kPad;
        const double est_w = std::max(40.0, cw - 90.0 - right), est_h = std::max(40.0, ch - 70.0 - top);
        Mapping& m = ax.mapping_;
        m.x_scale = ax.x_scale_;
        m.y_scale = ax.y_scale_;
        m.y_ticks = make_ticks(bounds.y, ax.y_lim_, ax.y_scale_, target_ticks(est_h, 55.0), unicode);
        if (ax.x_categories_) {
          m.x_ticks = AxisTicks{};
          m.x_ticks.limits = ax.x_lim_ ? *ax.x_lim_
                                       : (bounds.x.empty() ? Interval{0.5, 1.5} : Interval{bounds.x.lo - 0.5, bounds.x.hi + 0.5});
          m.x_ticks.values = ax.x_categories_->first;
          const double spacing = est_w / std::max<std::size_t>(1, ax.x_categories_->second.size());
          for (const auto& l : ax.x_categories_->second) {
            m.x_ticks.labels.push_back(wrap_category(text, l, options_.font_px, 0.92 * spacing));
          }
        } else {
          m.x_ticks = make_ticks(bounds.x, ax.x_lim_, ax.x_scale_, target_ticks(est_w, 110.0), unicode);
        }
        m.x = m.x_ticks.limits;
        m.y = m.y_ticks.limits;
        if (!ax.y_lim_ && !bounds.y.empty()) pad_touching_limits(m.y, bounds.y, ax.y_scale_);
        const int ylabel_w = ax.ylabel_.empty() ? 0 : label_h + kPad / 2;
        const int left = kPad / 2 + ylabel_w + widest_label(text, m.y_ticks, options_.font_px) + kTickLen + 8;
        const int xlabel_h = ax.xlabel_.empty() ? 0 : label_h + kPad / 2;
        int bottom = kTickLen + 4 + tick_h + xlabel_h + kPad / 2;
        m.left_px = cx + left;
        m.top_px = cy + top;
        m.width_px = std::max(20, cw - left - right);
        if (AxesPainter::needs_vertical_x_labels(ax, text, options_.font_px)) {
          bottom += widest_label(text, m.x_ticks, options_.font_px) - tick_h + 6;
        } else {
          bottom += (max_lines(m.x_ticks) - 1) * tick_h;
        }
        m.height_px = std::max(20, ch - top - bottom);
        if (ax.text_panel_) break;
        if (ax.equal_aspect_ && ax.x_scale_ == Scale::kLinear && ax.y_scale_ == Scale::kLinear) {
          // Grow the tighter axis about its centre until both have the same units per pixel.
          const double ux = (m.x.hi - m.x.lo) / m.width_px, uy = (m.y.hi - m.y.lo) / m.height_px;
          if (ux > uy) {
            const double c0 = 0.5 * (m.y.lo + m.y.hi), half = 0.5 * ux * m.height_px;
            m.y = {c0 - half, c0 + half};
            m.y_ticks = linear_ticks(m.y, target_ticks(m.height_px, 55.0), false, unicode);
          } else {
            const double c0 = 0.5 * (m.x.lo + m.x.hi), half = 0.5 * uy * m.width_px;
            m.x = {c0 - half, c0 + half};
            m.x_ticks = linear_ticks(m.x, target_ticks(m.width_px, 110.0), false, unicode);
          }
        }
        if (pass == 1 || ax.legend_ != LegendPlace::kAuto || ax.legend_outside_) break;
        const cv::Size lsize = painter.legend_size();
        if (lsize.width == 0) break;
        const std::size_t covered = painter.best_corner(lsize).second;
        const bool room_outside = cw - left - right - lsize.width - kPad > 0.55 * cw;
        if (covered == 0 || !room_outside) break;
        ax.legend_outside_ = true;
      }
    }
  }
}

std::vector<std::uint8_t> Figure::png() {
  layout();
  cv::Mat image(options_.height_px, options_.width_px, CV_8UC3, cv::Scalar::all(255));
  const TextRenderer& text = impl_->text;
  if (!title_.empty()) {
    const int px = options_.font_px + 7;
    const cv::Size s = text.measure(title_, px);
    text.draw(image, title_, {options_.width_px / 2 - s.width / 2, kPad / 2 + 2}, px, kText);
  }
  if (!note_.empty()) {
    const int px = options_.font_px + 1;
    const cv::Size s = text.measure(note_, px);
    const int y = title_.empty() ? kPad / 2 : text.measure(title_, options_.font_px + 7).height + kPad / 2 + 2;
    text.draw(image, note_, {options_.width_px / 2 - s.width / 2, y}, px, Color{150, 50, 0});
  }
  const int title_h = header_height();
  const double cell_w = static_cast<double>(options_.width_px) / options_.cols;
  const double cell_h = static_cast<double>(options_.height_px - title_h) / options_.rows;
  for (int r = 0; r < options_.rows; ++r) {
    for (int c = 0; c < options_.cols; ++c) {
      if (hidden_[static_cast<std::size_t>(r * options_.cols + c)]) continue;
      const int cx = static_cast<int>(std::lround(c * cell_w)), cy = title_h + static_cast<int>(std::lround(r * cell_h));
      const cv::Rect cell(cx, cy, static_cast<int>(std::lround((c + 1) * cell_w)) - cx,
                          title_h + static_cast<int>(std::lround((r + 1) * cell_h)) - cy);
      AxesPainter{at(r, c), text, options_.font_px, image}.draw(cell);
    }
  }
  std::vector<std::uint8_t> bytes;
  // Fixed compression settings: same pixels ⇒ same bytes.
  if (!cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, 6, cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_DEFAULT})) {
    throw std::runtime_error("Figure::png: PNG encoding failed");
  }
  return bytes;
}

void Figure::save(const std::filesystem::path& path) {
  const auto bytes = png();
  optimize::write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace safeprio::reports
