// Figure 7: the robot at several instants of the best rollout, rendered
// headless (orthographic, flat shading, painter's order) with the obstacles.
#include "figures/run_panels.hpp"
#include "data/series.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace safeprio::reports {
namespace {

constexpr int kFrames = 6;
const Color kObstacleColor{170, 170, 170};
const Color kRobotColor{240, 160, 60};

struct Scene {
  std::vector<TriangleMesh> obstacle_meshes;
  std::vector<PlacedMesh> obstacles;
};

Scene obstacle_scene(const RunData& run) {
  Scene s;
  if (!run.result) return s;
  s.obstacle_meshes.reserve(run.result->obstacles.size());
  for (const auto& o : run.result->obstacles) {
    s.obstacle_meshes.push_back(o.type == "sphere" ? sphere_mesh(o.radius_m, 12, 20) : box_mesh(o.half_extents_m));
  }
  for (std::size_t i = 0; i < run.result->obstacles.size(); ++i) {
    const auto& o = run.result->obstacles[i];
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = o.rotation;
    pose.translation() = o.center_m;
    s.obstacles.push_back({&s.obstacle_meshes[i], pose, kObstacleColor, true});
  }
  return s;
}

struct Extent {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -std::numeric_limits<double>::infinity();
  double y0 = x0, y1 = x1;
  void add(const Eigen::Vector2d& p) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return;
    x0 = std::min(x0, p.x());
    x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y());
    y1 = std::max(y1, p.y());
  }
  bool empty() const { return !(x0 <= x1); }
};

}  // namespace

ReportFigure filmstrip_figure(const RunData& run, const RobotGeometry* robot, const std::string& no_robot_reason) {
  const FigureOptions o = FigureOptions::grid(1500, 1000, 2, 3);
  ReportFigure f{"filmstrip.png",
                 "The robot at six instants of the best rollout (orthographic view, flat shading, painter's depth "
                 "order), with the obstacles and the end effector's path so far.",
                 Figure(o), {}, {}};
  f.figure.title(run.result ? "Filmstrip — " + run.result->scenario + ", " + run.result->algo : "Filmstrip");
  const View view = View::oblique(-60.0 * std::numbers::pi / 180.0, 25.0 * std::numbers::pi / 180.0);
  const Scene scene = obstacle_scene(run);

  if (!run.rollout) {
    f.problems.push_back(run.rollout_error);
    for (int i = 0; i < kFrames; ++i) {
      f.figure.axes(i).title("instant " + std::to_string(i + 1)).xlabel("view x (m)").ylabel("view y (m)");
      f.figure.axes(i).message(run.rollout_error);
    }
    return f;
  }
  const CsvTable& t = *run.rollout;
  if (!t.has("t")) {
    for (int i = 0; i < kFrames; ++i) f.figure.axes(i).message(t.source() + ": no time column 't'");
    return f;
  }
  const auto& time = t.column("t");
  const auto frames = panels::frame_names(run);

  // Joint columns in the robot geometry's order (robot meshes need all of them).
  std::vector<const std::vector<double>*> q_columns;
  std::string robot_problem;
  if (robot) {
    for (const auto& name : robot->joint_names()) {
      if (!t.has("q_" + name)) {
        robot_problem = t.source() + ": no column 'q_" + name + "' for the robot's meshes";
        q_columns.clear();
        break;
      }
      q_columns.push_back(&t.column("q_" + name));
    }
  } else {
    robot_problem = (no_robot_reason.empty() ? std::string("robot meshes unavailable") : no_robot_reason) +
                    " — showing obstacles, targets, end effector and check points only";
  }

  std::vector<std::size_t> instants;
  for (int i = 0; i < kFrames; ++i) {
    instants.push_back(static_cast<std::size_t>(std::lround((t.rows() - 1) * i / (kFrames - 1.0))));
  }

  // Render every instant first: the panels share limits so motion is comparable.
  std::vector<std::vector<ShadedTriangle>> rendered;
  Extent extent;
  for (std::size_t k : instants) {
    std::vector<PlacedMesh> meshes = scene.obstacles;
    if (robot && !q_columns.empty()) {
      Eigen::VectorXd q(static_cast<Eigen::Index>(q_columns.size()));
      for (std::size_t j = 0; j < q_columns.size(); ++j) q[static_cast<Eigen::Index>(j)] = (*q_columns[j])[k];
      if (q.allFinite()) {
        for (auto pm : robot->meshes(q)) {
          if (pm.color == colors::kGrey) pm.color = kRobotColor;
          meshes.push_back(pm);
        }
      }
    }
    rendered.push_back(render_meshes(meshes, view));
    for (const auto& tri : rendered.back()) {
      for (const auto& p : tri.screen_m) extent.add(p);
    }
  }
  std::vector<std::vector<Eigen::Vector2d>> frame_paths(frames.size());
  for (std::size_t fi = 0; fi < frames.size(); ++fi) {
    const std::string base = "pos_" + frames[fi] + "_";
    if (!t.has(base + "y") || !t.has(base + "z")) continue;
    const auto &x = t.column(base + "x"), &y = t.column(base + "y"), &z = t.column(base + "z");
    for (std::size_t k = 0; k < t.rows(); ++k) {
      frame_paths[fi].push_back(view.project({x[k], y[k], z[k]}));
      extent.add(frame_paths[fi].back());
    }
  }
  std::vector<Eigen::Vector2d> targets;
  if (run.scenario) {
    for (const auto& target : run.scenario->targets) {
      targets.push_back(view.project(target.position_m));
      extent.add(targets.back());
    }
  }
  if (extent.empty()) extent = {-1, 1, -1, 1};
  const double pad = 0.06 * std::max({extent.x1 - extent.x0, extent.y1 - extent.y0, 0.1});

  for (int i = 0; i < kFrames; ++i) {
    Axes& ax = f.figure.axes(i);
    const std::size_t k = instants[static_cast<std::size_t>(i)];
    ax.title("t = " + format_number(time[k]) + " s").xlabel("view x (m)").ylabel("view y (m)").equal_aspect();
    ax.xlim(extent.x0 - pad, extent.x1 + pad).ylim(extent.y0 - pad, extent.y1 + pad);
    ax.legend(i == 0 ? LegendPlace::kAuto : LegendPlace::kNone);
    // Obstacles are see-through so the robot behind a wall stays visible.
    for (const auto& tri : rendered[static_cast<std::size_t>(i)]) {
      ax.polygon({tri.screen_m[0].x(), tri.screen_m[1].x(), tri.screen_m[2].x()},
                 {tri.screen_m[0].y(), tri.screen_m[1].y(), tri.screen_m[2].y()}, tri.color, std::nullopt,
                 tri.translucent ? 0.45 : 1.0);
    }
    for (std::size_t fi = 0; fi < frames.size(); ++fi) {
      const auto& path = frame_paths[fi];
      if (path.empty()) continue;
      std::vector<double> xs, ys;
      for (std::size_t s = 0; s <= k && s < path.size(); ++s) {
        xs.push_back(path[s].x());
        ys.push_back(path[s].y());
      }
      const Color c = series_color(fi);
      if (fi == 0) ax.line(xs, ys, {c, 1.5, true, {}});
      ax.markers({path[std::min(k, path.size() - 1)].x()}, {path[std::min(k, path.size() - 1)].y()},
                 {c, fi == 0 ? Marker::kDiamond : Marker::kCircle, fi == 0 ? 11.0 : 8.0, true, frames[fi]});
    }
    for (std::size_t g = 0; g < targets.size(); ++g) {
      ax.markers({targets[g].x()}, {targets[g].y()}, {colors::kBlack, Marker::kStar, 13.0, true, g == 0 ? "target" : ""});
    }
  }
  if (!robot_problem.empty()) {
    f.figure.note(robot_problem);
    f.problems.push_back(robot_problem);
  }
  f.numbers.emplace_back("instants shown", std::to_string(kFrames) + " from t = " + format_number(time[instants.front()]) +
                                               " s to " + format_number(time[instants.back()]) + " s");
  return f;
}

}  // namespace safeprio::reports
