// Figure 7 (and the paper's Fig. 8A): the robot at several instants of the
// best rollout, rendered headless (orthographic, flat shading, painter's
// order) with the obstacles; and the same scene at every 0.25 s as an
// animated WebP (the paper's video).
#include "figures/run_panels.hpp"
#include "data/series.hpp"

#include "safeprio/engine/model/planar_hull.hpp"
#include "plot/mp4_video.hpp"
#include "plot/webp_animation.hpp"

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace safeprio::reports {
namespace {

constexpr int kFrames = 6;
constexpr double kAnimationStepS = 0.25;    // simulated time between frames
constexpr double kAnimationSpeedup = 2.5;   // playback speed over real time
constexpr int kAnimationWidth = 480, kAnimationHeight = 400;
const Color kObstacleColor{170, 170, 170};
const Color kRobotColor{240, 160, 60};
const Color kSoleColor{80, 90, 105};
const Color kGroundFill{214, 222, 205};
const Color kGroundEdge{150, 160, 140};
constexpr double kGroundPadM = 0.25;  // ground drawn this far around the feet and the base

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


// Everything drawing an instant needs, rendered once for a list of rows.
struct Stage {
  const std::vector<double>* time = nullptr;
  std::vector<std::size_t> instants;  // rows of the rollout
  std::vector<std::vector<ShadedTriangle>> rendered;
  std::vector<std::string> frames;
  std::vector<std::vector<Eigen::Vector2d>> frame_paths;
  std::vector<Eigen::Vector2d> targets;
  std::vector<Eigen::Vector2d> ground;  // the ground's rectangle around the robot, projected (floating base)
  // Per instant the soles' silhouettes, drawn over the robot: a foot's mesh
  // usually encloses its contact box.
  std::vector<std::vector<std::vector<Eigen::Vector2d>>> soles;
  Extent extent;
  double pad = 0.0;
  std::string robot_problem;
};

// A floating base's recorded pose (base_x … base_qw), when the series has it.
struct BaseTrack {
  std::vector<const std::vector<double>*> columns;
  explicit BaseTrack(const CsvTable& t) {
    for (const char* c : {"base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw"}) {
      if (!t.has(c)) {
        columns.clear();
        return;
      }
      columns.push_back(&t.column(c));
    }
  }
  bool present() const { return !columns.empty(); }
  double at(std::size_t k, int i) const { return (*columns[static_cast<std::size_t>(i)])[k]; }
  Eigen::Isometry3d pose(std::size_t k) const {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = Eigen::Quaterniond(at(k, 6), at(k, 3), at(k, 4), at(k, 5)).normalized().toRotationMatrix();
    p.translation() = Eigen::Vector3d(at(k, 0), at(k, 1), at(k, 2));
    return p;
  }
};

// The rollout's rows to show: `count` evenly spaced from the first to the last.
std::vector<std::size_t> even_rows(std::size_t rows, int count) {
  std::vector<std::size_t> out;
  for (int i = 0; i < count; ++i)
    out.push_back(static_cast<std::size_t>(std::lround((rows - 1) * i / std::max(1.0, count - 1.0))));
  return out;
}

// Renders `instants` of the rollout `t` (which must have a "t" column).
Stage make_stage(const RunData& run, const CsvTable& t, const RobotGeometry* robot, const std::string& no_robot_reason,
                 std::vector<std::size_t> instants) {
  Stage st;
  st.time = &t.column("t");
  st.instants = std::move(instants);
  st.frames = panels::frame_names(run);
  const View view = View::oblique(-60.0 * std::numbers::pi / 180.0, 25.0 * std::numbers::pi / 180.0);
  const Scene scene = obstacle_scene(run);

  // Joint columns in the robot geometry's order (robot meshes need all of them).
  std::vector<const std::vector<double>*> q_columns;
  if (robot) {
    for (const auto& name : robot->joint_names()) {
      if (!t.has("q_" + name)) {
        st.robot_problem = t.source() + ": no column 'q_" + name + "' for the robot's meshes";
        q_columns.clear();
        break;
      }
      q_columns.push_back(&t.column("q_" + name));
    }
  } else {
    st.robot_problem = (no_robot_reason.empty() ? std::string("robot meshes unavailable") : no_robot_reason) +
                       " — showing obstacles, targets, end effector and check points only";
  }

  // A floating base stands where the series recorded it, on the ground, its
  // soles drawn as the boxes of config.yaml's contacts.feet.
  const BaseTrack track(t);
  const ContactsInfo* contacts = run.scenario && run.scenario->contacts ? &*run.scenario->contacts : nullptr;
  std::vector<TriangleMesh> soles;
  if (contacts && track.present()) {
    for (const auto& foot : contacts->feet) soles.push_back(box_mesh(0.5 * foot.size_m));
  }
  Extent footprint;  // world x-y of the base and the soles over the instants
  auto on_ground = [&](const Eigen::Vector3d& p) { footprint.add(p.head<2>()); };

  // Render every instant first: the panels share limits so motion is comparable.
  for (std::size_t k : st.instants) {
    std::vector<PlacedMesh> meshes = scene.obstacles;
    st.soles.emplace_back();
    const bool floating = track.present() && track.pose(k).matrix().allFinite();
    if (floating) on_ground(track.pose(k).translation());
    if (robot && !q_columns.empty()) {
      Eigen::VectorXd q(static_cast<Eigen::Index>(q_columns.size()));
      for (std::size_t j = 0; j < q_columns.size(); ++j) q[static_cast<Eigen::Index>(j)] = (*q_columns[j])[k];
      if (q.allFinite()) {
        for (auto pm : floating ? robot->meshes_at(q, track.pose(k)) : robot->meshes(q)) {
          if (pm.color == colors::kGrey) pm.color = kRobotColor;
          meshes.push_back(pm);
        }
        for (std::size_t f = 0; f < soles.size() && floating; ++f) {
          const FootInfo& foot = contacts->feet[f];
          const auto frame = robot->link_pose(foot.frame, q, track.pose(k));
          if (!frame) {
            st.robot_problem = "the robot has no link '" + foot.frame + "' (config.yaml contacts.feet): sole not drawn";
            continue;
          }
          // The sole frame sits at the centre of the sole's lower face, z into the sole.
          const Eigen::Isometry3d centre = *frame * Eigen::Translation3d(0, 0, 0.5 * foot.size_m.z());
          meshes.push_back({&soles[f], centre, kSoleColor});
          on_ground(centre.translation());
          std::vector<Eigen::Vector2d> corners;
          for (const auto& v : soles[f].vertices_m) corners.push_back(view.project(centre * v));
          st.soles.back().push_back(engine::planar_convex_hull(corners));
        }
      }
    }
    st.rendered.push_back(render_meshes(meshes, view));
    for (const auto& tri : st.rendered.back()) {
      for (const auto& p : tri.screen_m) st.extent.add(p);
    }
  }
  st.frame_paths.resize(st.frames.size());
  for (std::size_t fi = 0; fi < st.frames.size(); ++fi) {
    const std::string base = "pos_" + st.frames[fi] + "_";
    if (!t.has(base + "y") || !t.has(base + "z")) continue;
    const auto &x = t.column(base + "x"), &y = t.column(base + "y"), &z = t.column(base + "z");
    for (std::size_t k = 0; k < t.rows(); ++k) {
      st.frame_paths[fi].push_back(view.project({x[k], y[k], z[k]}));
      st.extent.add(st.frame_paths[fi].back());
    }
  }
  if (run.scenario) {
    for (const auto& target : run.scenario->targets) {
      st.targets.push_back(view.project(target.position_m));
      st.extent.add(st.targets.back());
    }
  }
  if (contacts && !footprint.empty()) {
    const double z = contacts->ground_height_m;
    for (const auto& [x, y] : {std::pair{footprint.x0 - kGroundPadM, footprint.y0 - kGroundPadM},
                               std::pair{footprint.x1 + kGroundPadM, footprint.y0 - kGroundPadM},
                               std::pair{footprint.x1 + kGroundPadM, footprint.y1 + kGroundPadM},
                               std::pair{footprint.x0 - kGroundPadM, footprint.y1 + kGroundPadM}}) {
      st.ground.push_back(view.project({x, y, z}));
      st.extent.add(st.ground.back());
    }
  }
  if (st.extent.empty()) st.extent = {-1, 1, -1, 1};
  st.pad = 0.06 * std::max({st.extent.x1 - st.extent.x0, st.extent.y1 - st.extent.y0, 0.1});
  return st;
}

// Instant i of the stage into `ax`: robot, see-through obstacles, paths so far, targets.
void draw_instant(Axes& ax, const Stage& st, std::size_t i, bool legend, double marker_scale) {
  const std::size_t k = st.instants[i];
  ax.title("t = " + format_number((*st.time)[k]) + " s").equal_aspect();
  ax.xlim(st.extent.x0 - st.pad, st.extent.x1 + st.pad).ylim(st.extent.y0 - st.pad, st.extent.y1 + st.pad);
  ax.legend(legend ? LegendPlace::kAuto : LegendPlace::kNone);
  // The ground first: seen from above, everything standing on it covers it.
  if (!st.ground.empty()) {
    std::vector<double> xs, ys;
    for (const auto& p : st.ground) {
      xs.push_back(p.x());
      ys.push_back(p.y());
    }
    ax.polygon(xs, ys, kGroundFill, kGroundEdge, 1.0, "ground");
  }
  // Obstacles are see-through so the robot behind a wall stays visible.
  for (const auto& tri : st.rendered[i]) {
    ax.polygon({tri.screen_m[0].x(), tri.screen_m[1].x(), tri.screen_m[2].x()},
               {tri.screen_m[0].y(), tri.screen_m[1].y(), tri.screen_m[2].y()}, tri.color, std::nullopt,
               tri.translucent ? 0.45 : 1.0);
  }
  for (std::size_t f = 0; f < st.soles[i].size(); ++f) {
    const auto& hull = st.soles[i][f];
    std::vector<double> xs, ys;
    for (std::size_t v = 0; v <= hull.size() && !hull.empty(); ++v) {
      xs.push_back(hull[v % hull.size()].x());
      ys.push_back(hull[v % hull.size()].y());
    }
    ax.line(xs, ys, {kSoleColor, 1.5, false, f == 0 ? "sole (contact box)" : ""});
  }
  for (std::size_t fi = 0; fi < st.frames.size(); ++fi) {
    const auto& path = st.frame_paths[fi];
    if (path.empty()) continue;
    std::vector<double> xs, ys;
    for (std::size_t s = 0; s <= k && s < path.size(); ++s) {
      xs.push_back(path[s].x());
      ys.push_back(path[s].y());
    }
    const Color c = series_color(fi);
    if (fi == 0) ax.line(xs, ys, {c, 1.5, true, {}});
    ax.markers({path[std::min(k, path.size() - 1)].x()}, {path[std::min(k, path.size() - 1)].y()},
               {c, fi == 0 ? Marker::kDiamond : Marker::kCircle, (fi == 0 ? 11.0 : 8.0) * marker_scale, true,
                st.frames[fi]});
  }
  for (std::size_t g = 0; g < st.targets.size(); ++g) {
    ax.markers({st.targets[g].x()}, {st.targets[g].y()},
               {colors::kBlack, Marker::kStar, 13.0 * marker_scale, true, g == 0 ? "target" : ""});
  }
}

}  // namespace

ReportFigure filmstrip_figure(const RunData& run, const RobotGeometry* robot, const std::string& no_robot_reason) {
  const FigureOptions o = FigureOptions::grid(1500, 1000, 2, 3);
  ReportFigure f{"filmstrip.png",
                 "The robot at six instants of the best rollout (orthographic view, flat shading, painter's depth "
                 "order), with the obstacles and the end effector's path so far; a floating base stands at its "
                 "recorded pose on the ground, its soles dark.",
                 Figure(o), {}, {}};
  f.figure.title(run.result ? "Filmstrip — " + run.result->scenario + ", " + run.result->algo : "Filmstrip");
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
  const Stage st = make_stage(run, t, robot, no_robot_reason, even_rows(t.rows(), kFrames));
  for (int i = 0; i < kFrames; ++i) {
    Axes& ax = f.figure.axes(i);
    ax.xlabel("view x (m)").ylabel("view y (m)");
    draw_instant(ax, st, static_cast<std::size_t>(i), i == 0, 1.0);
  }
  if (!st.robot_problem.empty()) {
    f.figure.note(st.robot_problem);
    f.problems.push_back(st.robot_problem);
  }
  const auto& time = *st.time;
  f.numbers.emplace_back("instants shown", std::to_string(kFrames) + " from t = " +
                                               format_number(time[st.instants.front()]) + " s to " +
                                               format_number(time[st.instants.back()]) + " s");
  return f;
}

ReportAnimation run_animation(const RunData& run, const RobotGeometry* robot, const std::string& no_robot_reason) {
  ReportAnimation a;
  a.file = "animation.webp";
  a.caption = "The best rollout as an animation (animated WebP, one frame every 0.25 s of simulated time, played "
              "at 2.5× real time): the robot, the see-through obstacles, the targets (stars) and the frames' paths.";
  if (!run.rollout) {
    a.problems.push_back(run.rollout_error);
    return a;
  }
  const CsvTable& t = *run.rollout;
  if (!t.has("t") || t.rows() < 2) {
    a.problems.push_back(t.source() + ": no time column 't' or fewer than two rows");
    return a;
  }
  // Rows nearest to t = 0, 0.25, 0.5, ... s (the rollout is recorded at a fixed stride).
  const auto& time = t.column("t");
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const double next = kAnimationStepS * static_cast<double>(rows.size());
    if (time[k] + 1e-9 >= next) rows.push_back(k);
  }
  if (rows.back() != t.rows() - 1) rows.push_back(t.rows() - 1);
  const Stage st = make_stage(run, t, robot, no_robot_reason, rows);
  std::vector<cv::Mat> frames;
  for (std::size_t i = 0; i < st.instants.size(); ++i) {
    Figure figure(FigureOptions::grid(kAnimationWidth, kAnimationHeight, 1, 1));
    figure.title(run.result ? run.result->scenario + " — best rollout" : "best rollout");
    draw_instant(figure.at(0, 0), st, i, i == 0, 0.8);
    const std::vector<std::uint8_t> png = figure.png();
    frames.push_back(cv::imdecode(png, cv::IMREAD_COLOR));
  }
  a.webp = encode_webp_animation(frames, static_cast<int>(std::lround(1000.0 * kAnimationStepS / kAnimationSpeedup)));
  Mp4Video mp4 = encode_mp4(frames, kAnimationSpeedup / kAnimationStepS);
  a.mp4 = std::move(mp4.bytes);
  a.mp4_codec = mp4.codec;
  a.mp4_note = mp4.why_not;
  a.frames = static_cast<int>(frames.size());
  a.width = kAnimationWidth;
  a.height = kAnimationHeight;
  if (!st.robot_problem.empty()) a.problems.push_back(st.robot_problem);
  a.numbers.emplace_back("frames", std::to_string(a.frames) + " of " + std::to_string(kAnimationWidth) + " × " +
                                       std::to_string(kAnimationHeight) + " px, " +
                                       format_number(1000.0 * kAnimationStepS / kAnimationSpeedup) + " ms each");
  a.numbers.emplace_back("file size", format_number(static_cast<double>(a.webp.size()) / 1024.0) + " KiB");
  if (!a.mp4.empty())
    a.numbers.emplace_back("animation.mp4", format_number(static_cast<double>(a.mp4.size()) / 1024.0) + " KiB, fourcc " +
                                                a.mp4_codec + ", " + format_number(kAnimationSpeedup / kAnimationStepS) +
                                                " frames/s");
  return a;
}

}  // namespace safeprio::reports
