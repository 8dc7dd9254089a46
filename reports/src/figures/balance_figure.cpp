// balance.png: a floating-base rollout's balance (docs/FORMATS.md, report
// files): each foot's centre of pressure in its sole, the CoM's ground
// projection in the support polygon, the feet's normal and tangential forces
// against the friction cone, and the base height, over time, with the margins
// and thresholds of constraints.balance and the samples that violate them:
// the balance constraint values g the rollout recorded (the g_NAME columns,
// the engine's own values), never computed again here.
#include "figures/run_panels.hpp"
#include "data/series.hpp"

#include "safeprio/engine/model/planar_hull.hpp"
#include "safeprio/engine/scenario/balance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace safeprio::reports {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const Color kSoleFill{225, 225, 225};
const Color kTraceColor = colors::kBlue;
const Color kViolationColor = colors::kVermillion;
const Color kLimitColor = colors::kVermillion;
const Color kPushColor{255, 228, 170};  // the shaded spans while a push acts

const std::vector<double>* column(const CsvTable& t, const std::string& name) {
  return t.has(name) ? &t.column(name) : nullptr;
}

struct Foot {
  std::string frame;
  const FootInfo* info = nullptr;  // size from config.yaml's contacts.feet
  const std::vector<double>*fn = nullptr, *ft = nullptr, *cop_x = nullptr, *cop_y = nullptr;
  const std::vector<double>*sole_x = nullptr, *sole_y = nullptr, *sole_yaw = nullptr;
  bool wrench() const { return fn && ft && cop_x && cop_y; }
  bool sole() const { return sole_x && sole_y && sole_yaw; }
};

// One balance constraint's recorded values g (g ≤ 0 safe), per row of the
// series: its g_NAME column, the engine's value of the sample at that row
// (its state x_k and the wrench of the step from x_k, docs/FORMATS.md).
struct Check {
  std::string name;  // as ConstraintLayout names it, e.g. "cop_x:r_sole_contact"
  const std::vector<double>* g = nullptr;
  long violated() const {
    return std::count_if(g->begin(), g->end(), [](double v) { return v > 0; });
  }
  double first_violation(const std::vector<double>& time) const {
    for (std::size_t k = 0; k < g->size(); ++k)
      if ((*g)[k] > 0) return time[k];
    return kNaN;
  }
};

// Everything the panels share: the series, the feet, the limits, the
// recorded balance constraints, and the first row that holds a measured
// wrench (the recorder writes the wrench of the previous step: zero in the
// row at t = 0, before any step).
struct Balance {
  const CsvTable* t = nullptr;
  const std::vector<double>* time = nullptr;
  std::vector<Foot> feet;
  double friction = 1.0, ground_m = 0.0;
  bool contacts_known = false;
  std::optional<BalanceLimits> limits;
  std::size_t first = 0;
  const std::vector<double>*com_x = nullptr, *com_y = nullptr;
  std::vector<Check> checks;  // every g_NAME column, in file order
  // The disturbances' force on the step from each row (push_fx, push_fy,
  // push_fz, world N): the spans [t_first, t_end) of consecutive rows with a
  // force, t_end the next row's time, and the largest |F| in each.
  struct Push {
    double from_s, to_s, peak_N;
    Eigen::Vector3d at_peak_N;
  };
  std::vector<Push> pushes;
  const Check* check(const std::string& name) const {
    for (const auto& c : checks)
      if (c.name == name) return &c;
    return nullptr;
  }
  bool soles() const {
    return std::all_of(feet.begin(), feet.end(), [](const Foot& f) { return f.sole() && f.info; });
  }
};

Balance balance_of(const RunData& run, const std::optional<BalanceLimits>& limits) {
  Balance b;
  b.t = &*run.rollout;
  b.time = &b.t->column("t");
  b.limits = limits;
  const ContactsInfo* contacts = run.scenario && run.scenario->contacts ? &*run.scenario->contacts : nullptr;
  if (contacts) {
    b.friction = contacts->friction;
    b.ground_m = contacts->ground_height_m;
    b.contacts_known = true;
  }
  std::vector<std::string> frames;
  if (contacts && !contacts->feet.empty()) {
    for (const auto& f : contacts->feet) frames.push_back(f.frame);
  } else {
    frames = series::names_between(*b.t, "fn_");
  }
  for (const auto& frame : frames) {
    Foot f;
    f.frame = frame;
    if (contacts) {
      for (const auto& info : contacts->feet)
        if (info.frame == frame) f.info = &info;
    }
    f.fn = column(*b.t, "fn_" + frame);
    f.ft = column(*b.t, "ft_" + frame);
    f.cop_x = column(*b.t, "cop_x_" + frame);
    f.cop_y = column(*b.t, "cop_y_" + frame);
    f.sole_x = column(*b.t, "sole_x_" + frame);
    f.sole_y = column(*b.t, "sole_y_" + frame);
    f.sole_yaw = column(*b.t, "sole_yaw_" + frame);
    b.feet.push_back(f);
  }
  b.com_x = column(*b.t, "com_x");
  b.com_y = column(*b.t, "com_y");
  for (const auto& name : series::names_between(*b.t, "g_")) b.checks.push_back({name, &b.t->column("g_" + name)});
  const auto *fx = column(*b.t, "push_fx"), *fy = column(*b.t, "push_fy"), *fz = column(*b.t, "push_fz");
  if (fx && fy && fz) {
    const auto& time = *b.time;
    const double stride = time.size() > 1 ? time[1] - time[0] : 0.0;
    for (std::size_t k = 0; k < time.size(); ++k) {
      const Eigen::Vector3d f((*fx)[k], (*fy)[k], (*fz)[k]);
      if (!(f.norm() > 0.0)) continue;
      const double end = k + 1 < time.size() ? time[k + 1] : time[k] + stride;
      if (!b.pushes.empty() && b.pushes.back().to_s == time[k]) {
        b.pushes.back().to_s = end;
      } else {
        b.pushes.push_back({time[k], end, 0.0, Eigen::Vector3d::Zero()});
      }
      if (f.norm() > b.pushes.back().peak_N) {
        b.pushes.back().peak_N = f.norm();
        b.pushes.back().at_peak_N = f;
      }
    }
  }
  bool unmeasured = b.t->rows() > 1;
  for (const auto& f : b.feet) {
    if (!f.wrench()) continue;
    for (const auto* c : {f.fn, f.ft, f.cop_x, f.cop_y}) unmeasured = unmeasured && (*c)[0] == 0.0;
  }
  b.first = unmeasured ? 1 : 0;
  return b;
}

// --- geometry ---------------------------------------------------------------

// The sole's rectangle in the world: its frame at (x, y) turned by yaw.
std::vector<Eigen::Vector2d> sole_corners(const Eigen::Vector3d& size, double x, double y, double yaw) {
  const Eigen::Rotation2Dd turn(yaw);
  std::vector<Eigen::Vector2d> out;
  for (const auto& [sx, sy] : {std::pair{1, 1}, std::pair{-1, 1}, std::pair{-1, -1}, std::pair{1, -1}})
    out.push_back(Eigen::Vector2d(x, y) + turn * Eigen::Vector2d(0.5 * sx * size.x(), 0.5 * sy * size.y()));
  return out;
}

// The support polygon at row k: the convex hull of every sole's lower-face corners.
std::vector<Eigen::Vector2d> support_polygon(const Balance& b, std::size_t k) {
  std::vector<Eigen::Vector2d> corners;
  for (const auto& f : b.feet) {
    for (const auto& c : sole_corners(f.info->size_m, (*f.sole_x)[k], (*f.sole_y)[k], (*f.sole_yaw)[k])) {
      if (c.allFinite()) corners.push_back(c);
    }
  }
  return engine::planar_convex_hull(corners);
}

// Signed depth of p in the convex polygon (the engine's com_support
// geometry, engine::convex_hull_depth): the distance to the nearest edge
// inside, minus the distance to the polygon outside; NaN for fewer than 3 corners.
double depth_in(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p) {
  if (polygon.size() < 3) return kNaN;
  return engine::convex_hull_depth(polygon.data(), static_cast<int>(polygon.size()), p);
}

// The polygon moved inward by `margin` (each edge's line shifted, neighbours
// intersected); empty when the margin swallows it.
std::vector<Eigen::Vector2d> shrunk(const std::vector<Eigen::Vector2d>& polygon, double margin) {
  const std::size_t n = polygon.size();
  if (n < 3) return {};
  std::vector<Eigen::Vector2d> normal(n), point(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d e = (polygon[(i + 1) % n] - polygon[i]).normalized();
    normal[i] = {-e.y(), e.x()};
    point[i] = polygon[i] + margin * normal[i];
  }
  std::vector<Eigen::Vector2d> out;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + n - 1) % n;
    Eigen::Matrix2d a;
    a << normal[j].transpose(), normal[i].transpose();
    if (std::abs(a.determinant()) < 1e-12) continue;
    out.push_back(a.inverse() * Eigen::Vector2d(normal[j].dot(point[j]), normal[i].dot(point[i])));
  }
  for (const auto& p : out) {
    if (!(depth_in(polygon, p) >= margin - 1e-9)) return {};
  }
  return out;
}

void outline(Axes& ax, const std::vector<Eigen::Vector2d>& pts, LineStyle style) {
  if (pts.empty()) return;
  std::vector<double> xs, ys;
  for (std::size_t i = 0; i <= pts.size(); ++i) {
    xs.push_back(pts[i % pts.size()].x());
    ys.push_back(pts[i % pts.size()].y());
  }
  ax.line(xs, ys, std::move(style));
}

void filled(Axes& ax, const std::vector<Eigen::Vector2d>& pts, Color fill, Color edge, std::string label) {
  std::vector<double> xs, ys;
  for (const auto& p : pts) {
    xs.push_back(p.x());
    ys.push_back(p.y());
  }
  ax.polygon(xs, ys, fill, edge, 1.0, std::move(label));
}

// --- violations -------------------------------------------------------------

// A limit of constraints.balance, NaN when not given (drawn and checked only when finite).
double limit(const Balance& b, std::optional<double> BalanceLimits::*key) {
  return b.limits && (*b.limits).*key ? *((*b.limits).*key) : kNaN;
}

std::string at_time(double t) { return "t = " + format_number(t) + " s"; }

std::vector<double> picked(const std::vector<double>& v, const std::vector<std::size_t>& rows) {
  return series::pick(v, rows);
}

std::vector<std::size_t> rows_where(const std::vector<double>& g) {
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < g.size(); ++k)
    if (g[k] > 0) rows.push_back(k);
  return rows;
}

// Crosses on the samples whose recorded g of any of `checks` is > 0.
void mark(Axes& ax, const std::vector<double>& xs, const std::vector<double>& ys,
          const std::vector<const Check*>& checks, const std::string& what) {
  std::vector<double> g(xs.size(), kNaN);
  for (const Check* c : checks) {
    if (!c) continue;
    for (std::size_t k = 0; k < g.size() && k < c->g->size(); ++k)
      if (!(g[k] >= (*c->g)[k])) g[k] = (*c->g)[k];
  }
  const auto rows = rows_where(g);
  if (rows.empty()) return;
  ax.markers(picked(xs, rows), picked(ys, rows),
             {kViolationColor, Marker::kCross, 9.0, true, what + " violated (" + std::to_string(rows.size()) + ")"});
}

// Start (circle) and end (square) of a trace, as the path figures mark them.
void ends(Axes& ax, const std::vector<double>& xs, const std::vector<double>& ys, std::size_t first, Color c) {
  std::size_t s = first, e = xs.size();
  while (s < e && !std::isfinite(xs[s] + ys[s])) ++s;
  while (e > s && !std::isfinite(xs[e - 1] + ys[e - 1])) --e;
  if (s >= e) return;
  ax.markers({xs[s]}, {ys[s]}, {c, Marker::kCircle, 10.0, true, "start"});
  ax.markers({xs[e - 1]}, {ys[e - 1]}, {c, Marker::kSquare, 10.0, false, "end"});
}

std::vector<double> from_first(const std::vector<double>& v, std::size_t first) {
  std::vector<double> out(v);
  for (std::size_t k = 0; k < first && k < out.size(); ++k) out[k] = kNaN;
  return out;
}

// The spans while a push acts, shaded from 0 to `top` under the traces (drawn first).
void shade_pushes(Axes& ax, const Balance& b, double top) {
  if (!std::isfinite(top) || !(top > 0.0)) return;
  bool labelled = false;
  for (const auto& p : b.pushes) {
    ax.polygon({p.from_s, p.to_s, p.to_s, p.from_s}, {0.0, 0.0, top, top}, kPushColor, std::nullopt, 1.0,
               labelled ? std::string() : "a push acts (disturbances)");
    labelled = true;
  }
}

// --- panels -----------------------------------------------------------------

void cop_panel(Axes& ax, const Balance& b, const Foot& f, panels::Numbers& numbers) {
  ax.title("CoP of " + f.frame + " in its sole").xlabel("sole x (m)").ylabel("sole y (m)").equal_aspect();
  const double margin = limit(b, &BalanceLimits::cop_margin_m);
  if (f.info) {
    const Eigen::Vector3d& s = f.info->size_m;
    filled(ax, sole_corners(s, 0, 0, 0), kSoleFill, colors::kGrey,
           "sole " + format_number(s.x()) + " × " + format_number(s.y()) + " m");
    if (std::isfinite(margin)) {
      const Eigen::Vector3d inner(s.x() - 2 * margin, s.y() - 2 * margin, s.z());
      if (inner.x() > 0 && inner.y() > 0)
        outline(ax, sole_corners(inner, 0, 0, 0), {kLimitColor, 1.5, true, "margin " + format_number(margin) + " m"});
    }
  } else {
    ax.message("sole size unknown: config.yaml has no contacts.feet entry for " + f.frame);
  }
  if (!f.wrench()) {
    ax.message(b.t->source() + ": no fn_/ft_/cop_x_/cop_y_" + f.frame + " columns");
    return;
  }
  // A foot without contact (no normal force) has no CoP: not drawn (the
  // engine counts its CoP constraints violated by the sole's half size,
  // docs/ENGINE.md "Balance constraints").
  auto x = from_first(*f.cop_x, b.first), y = from_first(*f.cop_y, b.first);
  for (std::size_t k = b.first; k < x.size(); ++k) {
    if ((*f.fn)[k] <= 0.0) x[k] = y[k] = kNaN;
  }
  ax.line(x, y, {kTraceColor, 1.8, false, "CoP over time"});
  ends(ax, x, y, b.first, kTraceColor);
  if (f.info) {
    const double hx = 0.5 * f.info->size_m.x(), hy = 0.5 * f.info->size_m.y();
    double closest = std::numeric_limits<double>::infinity(), when = kNaN;
    for (std::size_t k = b.first; k < x.size(); ++k) {
      const double d = std::min(hx - std::abs(x[k]), hy - std::abs(y[k]));
      if (std::isfinite(d) && d < closest) {
        closest = d;
        when = (*b.time)[k];
      }
    }
    if (std::isfinite(closest))
      numbers.emplace_back("CoP closest to the sole's edge, " + f.frame,
                           format_number(closest) + " m inside (" + at_time(when) + ")");
  }
  mark(ax, x, y, {b.check("cop_x:" + f.frame), b.check("cop_y:" + f.frame)}, "CoP margin");
  ax.include_y(0.0);
}

void forces_panel(Axes& ax, const Balance& b, const Foot& f, panels::Numbers& numbers) {
  ax.title("Contact forces on " + f.frame).xlabel("time t (s)").ylabel("force (N)");
  if (!f.wrench()) {
    ax.message(b.t->source() + ": no fn_/ft_" + f.frame + " columns");
    return;
  }
  const auto fn = from_first(*f.fn, b.first), ft = from_first(*f.ft, b.first);
  std::vector<double> cone(fn.size());
  for (std::size_t k = 0; k < fn.size(); ++k) cone[k] = b.friction * fn[k];
  shade_pushes(ax, b, std::max(series::finite_max(fn), series::finite_max(ft)));
  ax.line(*b.time, fn, {colors::kBlue, 2.0, false, "normal force f_n"});
  ax.line(*b.time, ft, {colors::kOrange, 2.0, false, "tangential force f_t"});
  ax.line(*b.time, cone, {colors::kBluishGreen, 1.5, true, "μ f_n (μ = " + format_number(b.friction) + ")"});
  if (!b.contacts_known) ax.message("config.yaml has no contacts: μ = 1 assumed");
  const double least = limit(b, &BalanceLimits::min_normal_force_N);
  if (std::isfinite(least)) ax.hline(least, {kLimitColor, 1.5, true, "minimum normal force " + format_number(least) + " N"});
  ax.include_y(0.0);
  double low = std::numeric_limits<double>::infinity(), low_t = kNaN, ratio = kNaN, ratio_t = kNaN;
  for (std::size_t k = b.first; k < fn.size(); ++k) {
    if (std::isfinite(fn[k]) && fn[k] < low) {
      low = fn[k];
      low_t = (*b.time)[k];
    }
    if (fn[k] > 0 && std::isfinite(ft[k]) && !(ft[k] / (b.friction * fn[k]) <= ratio)) {
      ratio = ft[k] / (b.friction * fn[k]);
      ratio_t = (*b.time)[k];
    }
  }
  if (std::isfinite(low)) numbers.emplace_back("least normal force, " + f.frame, format_number(low) + " N (" + at_time(low_t) + ")");
  if (std::isfinite(ratio))
    numbers.emplace_back("largest f_t / (μ f_n), " + f.frame, format_number(ratio) + " (" + at_time(ratio_t) + ")");
  mark(ax, *b.time, ft, {b.check("friction:" + f.frame)}, "friction cone");
  mark(ax, *b.time, fn, {b.check("normal_force:" + f.frame)}, "minimum normal force");
}

void com_panel(Axes& ax, const Balance& b, panels::Numbers& numbers) {
  ax.title("CoM ground projection in the support polygon").xlabel("world x (m)").ylabel("world y (m)").equal_aspect();
  const double margin = limit(b, &BalanceLimits::com_margin_m);
  const bool soles = !b.feet.empty() && b.soles();
  const std::size_t last = b.t->rows() - 1;
  if (soles) {
    const auto start = support_polygon(b, 0);
    const auto end = support_polygon(b, last);
    filled(ax, start, kSoleFill, colors::kGrey, "support polygon at the start");
    for (const auto& f : b.feet)
      outline(ax, sole_corners(f.info->size_m, (*f.sole_x)[0], (*f.sole_y)[0], (*f.sole_yaw)[0]),
              {colors::kGrey, 1.0, false, {}});
    // Drawn again at the end when a corner moved by more than 1 mm (the
    // hulls may list their corners from a different one).
    double moved = 0;
    for (const auto& p : end) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& q : start) nearest = std::min(nearest, (p - q).norm());
      moved = std::max(moved, nearest);
    }
    if (start.size() != end.size() || moved > 1e-3) outline(ax, end, {colors::kBlack, 1.2, true, "support polygon at the end"});
    if (std::isfinite(margin)) outline(ax, shrunk(start, margin), {kLimitColor, 1.5, true, "margin " + format_number(margin) + " m"});
  } else if (b.feet.empty()) {
    ax.message("no feet: config.yaml has no contacts.feet and the series no fn_<frame> columns");
  } else {
    std::string missing;
    for (const auto& f : b.feet) {
      if (!f.sole()) missing += (missing.empty() ? "" : ", ") + ("sole_x/sole_y/sole_yaw_" + f.frame);
      else if (!f.info) missing += (missing.empty() ? "" : ", ") + ("the size of " + f.frame + " (config.yaml contacts.feet)");
    }
    ax.message("support polygon unknown: no " + missing);
  }
  if (!b.com_x || !b.com_y) {
    ax.message(b.t->source() + ": no com_x/com_y columns: the CoM is not drawn");
    return;
  }
  const auto& x = *b.com_x;
  const auto& y = *b.com_y;
  ax.line(x, y, {kTraceColor, 1.8, false, "CoM projection over time"});
  ends(ax, x, y, 0, kTraceColor);
  mark(ax, x, y, {b.check("com_support")}, "CoM margin");
  if (!soles) return;
  std::vector<double> depth(x.size(), kNaN);
  double closest = std::numeric_limits<double>::infinity(), when = kNaN;
  for (std::size_t k = 0; k < x.size(); ++k) {
    depth[k] = depth_in(support_polygon(b, k), {x[k], y[k]});
    if (std::isfinite(depth[k]) && depth[k] < closest) {
      closest = depth[k];
      when = (*b.time)[k];
    }
  }
  if (std::isfinite(closest))
    numbers.emplace_back("CoM closest to the support polygon's edge",
                         format_number(closest) + " m " + (closest >= 0 ? "inside" : "OUTSIDE") + " (" + at_time(when) + ")");
}

void height_panel(Axes& ax, const Balance& b, panels::Numbers& numbers) {
  ax.title("Base height above the ground").xlabel("time t (s)").ylabel("root link height z − z_ground (m)");
  const std::vector<double>* z = column(*b.t, "base_z");
  if (!z) {
    ax.message(b.t->source() + ": no base_z column");
    return;
  }
  std::vector<double> h(z->size());
  for (std::size_t k = 0; k < h.size(); ++k) h[k] = (*z)[k] - b.ground_m;
  shade_pushes(ax, b, series::finite_max(h));
  ax.line(*b.time, h, {kTraceColor, 2.0, false, "base height"});
  // Unset in constraints.balance: half the height at the (seated) start, as the rollout resolves it.
  double least = limit(b, &BalanceLimits::min_base_height_m);
  const bool from_start = b.limits && !std::isfinite(least) && std::isfinite(h.front());
  if (from_start) least = 0.5 * h.front();
  if (std::isfinite(least))
    ax.hline(least, {kLimitColor, 1.5, true,
                     "fall threshold " + format_number(least) + " m" + (from_start ? " (half the start's)" : "")});
  ax.include_y(0.0);
  double low = std::numeric_limits<double>::infinity(), low_t = kNaN;
  for (std::size_t k = 0; k < h.size(); ++k) {
    if (std::isfinite(h[k]) && h[k] < low) {
      low = h[k];
      low_t = (*b.time)[k];
    }
  }
  if (std::isfinite(low)) numbers.emplace_back("lowest base height", format_number(low) + " m (" + at_time(low_t) + ")");
  mark(ax, *b.time, h, {b.check("base_height")}, "base height");
}

// The foot a status names as lost: "… foot 'FRAME' lost contact …" (the
// rollout's words, engine/rollout), or "".
std::string lost_foot_in(const std::string& status) {
  const std::string open = "foot '", close = "' lost contact";
  const std::size_t end = status.find(close);
  if (end == std::string::npos) return {};
  const std::size_t start = status.rfind(open, end);
  return start == std::string::npos ? std::string() : status.substr(start + open.size(), end - start - open.size());
}

// The time a status gives, "… at t = T s…", as printed, or "".
std::string time_in(const std::string& status) {
  const std::string key = "at t = ";
  const std::size_t at = status.find(key);
  if (at == std::string::npos) return {};
  const std::size_t end = status.find(" s", at + key.size());
  return end == std::string::npos ? std::string() : status.substr(at + key.size(), end - at - key.size());
}

// What went wrong, said plainly: a fall (the base below the threshold), a
// foot that lost contact or a rollout that ended early, as result.json's
// best_status (the re-simulated best's status) names them. Empty when none.
std::string verdict(const RunData& run, const Balance& b) {
  std::vector<std::string> parts;
  if (const Check* c = b.check("base_height"); c && c->violated() > 0)
    parts.push_back("THE ROBOT FALLS at " + at_time(c->first_violation(*b.time)) + " (base below the threshold)");
  const std::string status = run.result && run.result->best_status ? *run.result->best_status : std::string();
  const std::string when = time_in(status);
  if (const std::string foot = lost_foot_in(status); !foot.empty()) {
    parts.push_back("FOOT " + foot + " LOST CONTACT" + (when.empty() ? "" : " at t = " + when + " s") +
                    " (result.json best_status: " + status + ")");
  } else if (status.rfind("diverged", 0) == 0) {
    parts.push_back("THE ROLLOUT DIVERGED" + (when.empty() ? "" : " at t = " + when + " s") +
                    " (result.json best_status: " + status + ")");
  } else if (!status.empty()) {
    parts.push_back("THE ROLLOUT ENDED EARLY" + (when.empty() ? "" : " at t = " + when + " s") +
                    " (result.json best_status: " + status + ")");
  } else if (!run.result || !run.result->best_status) {
    // No status to read (a series without its result.json): a series that
    // stops before the episode's end says only that the rollout ended early.
    const auto& time = *b.time;
    const double end = time.back();
    const double stride = time.size() > 1 ? time[time.size() - 1] - time[time.size() - 2] : 0.0;
    if (run.scenario && std::isfinite(run.scenario->duration_s) && end + 1.5 * stride < run.scenario->duration_s)
      parts.push_back("THE ROLLOUT ENDED EARLY at t ≈ " + format_number(end) + " s of " +
                      format_number(run.scenario->duration_s) + " s (no best_status in result.json to say why; "
                      "`safeprio simulate` prints it)");
  }
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : "; ") + p;
  return out;
}

}  // namespace

bool balance_figure_applies(const RunData& run) {
  if (!run.rollout || !run.rollout->has("t")) return false;
  return run.rollout->has("base_z") && !series::names_between(*run.rollout, "fn_").empty();
}

ReportFigure balance_figure(const RunData& run, const std::optional<BalanceLimits>& limits) {
  if (!balance_figure_applies(run)) {
    ReportFigure f{"balance.png", "Balance of the best rollout.", Figure(FigureOptions::grid(1200, 500, 1, 1)), {}, {}};
    const std::string why = run.rollout ? run.rollout->source() + ": not a floating-base rollout (no t, base_z or fn_<frame> columns)"
                                        : run.rollout_error;
    f.figure.title("Balance").at(0, 0).message(why);
    f.problems.push_back(why);
    return f;
  }
  const Balance b = balance_of(run, limits);
  const int n = static_cast<int>(b.feet.size());
  const int cols = n + 1;
  ReportFigure f{"balance.png",
                 "Balance of the best rollout: each foot's centre of pressure in its sole (sole frame), the CoM's "
                 "ground projection in the support polygon (world), each foot's normal and tangential force "
                 "against μ times the normal force, and the base height, over time; dashed: the margins and "
                 "thresholds of constraints.balance, crosses: the samples that violate them.",
                 Figure(FigureOptions::grid(std::max(1200, 520 * cols), 1000, 2, cols)), {}, {}};
  for (int i = 0; i < n; ++i) {
    const Foot& foot = b.feet[static_cast<std::size_t>(i)];
    cop_panel(f.figure.at(0, i), b, foot, f.numbers);
    forces_panel(f.figure.at(1, i), b, foot, f.numbers);
  }
  com_panel(f.figure.at(0, n), b, f.numbers);
  height_panel(f.figure.at(1, n), b, f.numbers);

  for (const auto& p : b.pushes) {
    const Eigen::Vector3d& force = p.at_peak_N;
    f.numbers.emplace_back("push from " + at_time(p.from_s) + " to " + at_time(p.to_s),
                           format_number(p.peak_N) + " N at most: (" + format_number(force.x()) + ", " +
                               format_number(force.y()) + ", " + format_number(force.z()) + ") N, world");
  }
  const std::string what = verdict(run, b);
  const std::vector<Check>& checks = b.checks;
  std::string title = "Balance — " + (run.result ? run.result->scenario + ", " + run.result->algo
                                                 : run.scenario && !run.scenario->name.empty() ? run.scenario->name
                                                                                               : run.dir.filename().string());
  long violated = 0;
  for (const auto& c : checks) {
    f.numbers.emplace_back("violated samples of " + c.name,
                           std::to_string(c.violated()) +
                               (c.violated() > 0 ? " (first at " + at_time(c.first_violation(*b.time)) + ")" : ""));
    violated += c.violated() > 0 ? 1 : 0;
  }
  std::string summary = what;
  if (summary.empty()) {
    if (checks.empty()) summary = "no fall, no foot lifts (no balance constraints recorded to check)";
    else if (violated == 0) summary = "kept: no fall, no foot lifts, no balance constraint violated";
    else summary = std::to_string(violated) + " balance constraint(s) violated; no fall, no foot lifts";
  }
  // The title keeps what happened and when; report.md has the explanations.
  std::string headline;
  for (std::size_t at = 0; at < summary.size();) {
    const std::size_t open = summary.find(" (", at);
    if (open == std::string::npos) {
      headline += summary.substr(at);
      break;
    }
    headline += summary.substr(at, open - at);
    const std::size_t close = summary.find(')', open);
    at = close == std::string::npos ? summary.size() : close + 1;
  }
  f.figure.title(title + ": " + headline);
  f.numbers.emplace_back("balance", summary);
  std::vector<std::string> notes;
  if (!limits) notes.push_back("config.yaml has no constraints.balance: no margins or thresholds drawn");
  if (limits && checks.empty())
    notes.push_back("no g_<constraint> columns (a series recorded without them): no violations marked");
  if (!limits && checks.empty()) notes.back() += ", no violations marked";
  if (!b.com_x || !b.com_y) notes.push_back("no com_x/com_y columns");
  if (!b.feet.empty() && !std::all_of(b.feet.begin(), b.feet.end(), [](const Foot& ft) { return ft.sole(); }))
    notes.push_back("no sole_x/sole_y/sole_yaw columns");
  if (!b.contacts_known) notes.push_back("config.yaml has no contacts: sole sizes unknown, μ = 1");
  std::string note;
  for (const auto& s : notes) note += (note.empty() ? "" : "; ") + s;
  if (!note.empty()) {
    f.figure.note(note);
    f.problems.push_back(b.t->source() + ", config.yaml: " + note);
  }
  if (b.first == 1) f.numbers.emplace_back("first wrench", "t = " + format_number((*b.time)[1]) + " s (none recorded before the first step)");
  return f;
}

}  // namespace safeprio::reports
