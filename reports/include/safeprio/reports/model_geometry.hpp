// Robot meshes for the filmstrip from the engine's RobotModel: each body's
// collision shapes (boxes, spheres, cylinders, convex hulls) placed by forward
// kinematics. Available when reports is built with the engine.
#pragma once

#include "safeprio/reports/robot_geometry.hpp"
#include "safeprio/reports/run_data.hpp"

#include <map>
#include <memory>
#include <string>

#ifdef SAFEPRIO_REPORTS_HAVE_ENGINE
#include "safeprio/engine/model/robot_model.hpp"
#endif

namespace safeprio::reports {

#ifdef SAFEPRIO_REPORTS_HAVE_ENGINE
class ModelGeometry final : public RobotGeometry {
 public:
  explicit ModelGeometry(engine::RobotModel model);
  std::vector<std::string> joint_names() const override;
  std::vector<PlacedMesh> meshes(const Eigen::VectorXd& q) const override;
  std::vector<PlacedMesh> meshes_at(const Eigen::VectorXd& q, const Eigen::Isometry3d& base) const override;
  std::optional<Eigen::Isometry3d> link_pose(const std::string& name, const Eigen::VectorXd& q,
                                             const Eigen::Isometry3d& base) const override;
  const engine::RobotModel& model() const { return model_; }

 private:
  struct Part {
    int body;  // -1 = the fixed base
    Eigen::Isometry3d in_body;
    std::size_t mesh;
  };
  engine::RobotModel model_;
  std::vector<TriangleMesh> meshes_;
  std::vector<Part> parts_;
};
#endif

/// The robot of a run directory as its rollouts had it (config.yaml's robot:
/// joints, named points, base pose; meshes found through robot.packages, then
/// `packages` (the command line), then the environment), or null with the
/// reason in `why_not` (no engine in this build, no config.yaml, URDF or mesh
/// unreadable, ...).
std::unique_ptr<RobotGeometry> robot_geometry_for(const RunData& run, std::string& why_not,
                                                  const std::map<std::string, std::string>& packages = {});

}  // namespace safeprio::reports
