#include "safeprio/reports/model_geometry.hpp"

#include "data/series.hpp"

#ifdef SAFEPRIO_REPORTS_HAVE_ENGINE
#include "safeprio/engine/model/rigid_body_dynamics.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"
#include "safeprio/engine/scenario/scenario_model.hpp"
#endif

#include <optional>

namespace safeprio::reports {

#ifdef SAFEPRIO_REPORTS_HAVE_ENGINE
namespace {

Eigen::Isometry3d isometry(const engine::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = p.rotation;
  t.translation() = p.translation_m;
  return t;
}

TriangleMesh shape_mesh(const engine::CollisionShape& s) {
  switch (s.type) {
    case engine::ShapeType::kBox: return box_mesh(s.half_extents_m);
    case engine::ShapeType::kSphere: return sphere_mesh(s.radius_m, 10, 16);
    case engine::ShapeType::kCylinder: return cylinder_mesh(s.radius_m, s.length_m, 20);
    case engine::ShapeType::kConvexHull: return convex_hull_mesh(s.vertices_m);
  }
  return {};
}

}  // namespace

ModelGeometry::ModelGeometry(engine::RobotModel model) : model_(std::move(model)) {
  auto add = [this](int body, const engine::CollisionShape& s) {
    meshes_.push_back(shape_mesh(s));
    parts_.push_back({body, isometry(s.pose), meshes_.size() - 1});
  };
  for (const auto& s : model_.base_shapes()) add(-1, s);
  for (int i = 0; i < model_.dof(); ++i) {
    for (const auto& s : model_.body(i).shapes) add(i, s);
  }
}

std::vector<std::string> ModelGeometry::joint_names() const { return model_.joint_names(); }

std::vector<PlacedMesh> ModelGeometry::meshes(const Eigen::VectorXd& q) const {
  return meshes_at(q, isometry(model_.base_pose()));
}

namespace {

// Body poses at q with the root link at `base` (the free-base recursion, so
// the model's own base pose plays no part).
engine::DynamicsWorkspace kinematics_at(const engine::RobotModel& model, const Eigen::VectorXd& q,
                                        const Eigen::Isometry3d& base) {
  engine::DynamicsWorkspace ws(model);
  engine::BaseState state;
  state.pose.rotation = base.linear();
  state.pose.translation_m = base.translation();
  engine::forward_kinematics_floating(model, ws, state, q, Eigen::VectorXd::Zero(q.size()));
  return ws;
}

Eigen::Isometry3d body_pose(const engine::DynamicsWorkspace& ws, int body, const Eigen::Isometry3d& base) {
  if (body < 0) return base;
  const auto& b = ws.bodies[static_cast<std::size_t>(body)];
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = b.rotation;
  pose.translation() = b.origin_m;
  return pose;
}

}  // namespace

std::vector<PlacedMesh> ModelGeometry::meshes_at(const Eigen::VectorXd& q, const Eigen::Isometry3d& base) const {
  const engine::DynamicsWorkspace ws = kinematics_at(model_, q, base);
  std::vector<PlacedMesh> out;
  out.reserve(parts_.size());
  for (const auto& part : parts_) {
    // Alternate two shades so neighbouring links stay distinguishable.
    const Color c = part.body < 0 ? Color{150, 150, 160} : (part.body % 2 ? Color{240, 160, 60} : Color{225, 120, 40});
    out.push_back({&meshes_[part.mesh], body_pose(ws, part.body, base) * part.in_body, c});
  }
  return out;
}

std::optional<Eigen::Isometry3d> ModelGeometry::link_pose(const std::string& name, const Eigen::VectorXd& q,
                                                          const Eigen::Isometry3d& base) const {
  if (!model_.has_link(name)) return std::nullopt;
  const engine::LinkFrame& link = model_.links()[static_cast<std::size_t>(model_.link_index(name))];
  return body_pose(kinematics_at(model_, q, base), link.body, base) * isometry(link.in_body);
}
#endif

std::unique_ptr<RobotGeometry> robot_geometry_for(const RunData& run, std::string& why_not,
                                                  const std::map<std::string, std::string>& packages) {
#ifdef SAFEPRIO_REPORTS_HAVE_ENGINE
  if (!run.scenario) {
    why_not = "robot meshes unavailable (" + (run.scenario_error.empty() ? "no config.yaml" : run.scenario_error) + ")";
    return nullptr;
  }
  if (run.scenario->urdf.empty()) {
    why_not = "robot meshes unavailable: config.yaml has no robot.urdf";
    return nullptr;
  }
  // The robot exactly as the rollouts had it: config.yaml's joints, packages
  // (relative to config.yaml) and base pose, then `packages`, then the environment.
  engine::RobotFiles files;
  files.load_collision = true;
  files.packages = packages;
  // A scenario or robot whose files are not all on this machine is drawn
  // without; a robot whose files are wrong gets the verdict of every other
  // command (ScenarioError: exit 2).
  std::optional<engine::Scenario> scenario;
  try {
    scenario.emplace(engine::load_scenario((run.dir / "config.yaml").string()));
  } catch (const std::exception& e) {
    why_not = std::string("robot meshes unavailable: ") + e.what();
    return nullptr;
  }
  try {
    return std::make_unique<ModelGeometry>(engine::load_scenario_robot(*scenario, files));
  } catch (const engine::RobotFilesMissing& e) {
    why_not = std::string("robot meshes unavailable: ") + e.what();
    return nullptr;
  }
#else
  (void)run;
  (void)packages;
  why_not = "robot meshes unavailable: this build of safeprio has no engine";
  return nullptr;
#endif
}

}  // namespace safeprio::reports
