#include "safeprio/engine/model/robot_model.hpp"

#include "safeprio/engine/model/rigid_body_dynamics.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace safeprio::engine {

std::vector<std::string> RobotModel::joint_names() const {
  std::vector<std::string> names;
  names.reserve(bodies_.size());
  for (const auto& body : bodies_) names.push_back(body.joint_name);
  return names;
}

int RobotModel::joint_index(const std::string& name) const {
  const auto it = joint_by_name_.find(name);
  if (it == joint_by_name_.end()) {
    throw std::invalid_argument(source_file_ + ": joint '" + name + "' is not an actuated joint of model '" +
                                name_ + "'");
  }
  return it->second;
}

int RobotModel::link_index(const std::string& name) const {
  const auto it = link_by_name_.find(name);
  if (it == link_by_name_.end()) {
    throw std::invalid_argument(source_file_ + ": link '" + name + "' is not in model '" + name_ + "'");
  }
  return it->second;
}

void RobotModel::set_body_mass(int body, const MassProperties& mass) {
  if (body < 0 || body >= dof()) throw std::invalid_argument("set_body_mass: body index out of range");
  if (!(mass.mass_kg >= 0.0) || !std::isfinite(mass.mass_kg) || !mass.com_m.allFinite() || !mass.inertia_kgm2.allFinite())
    throw std::invalid_argument("set_body_mass: body " + bodies_[static_cast<std::size_t>(body)].link_name +
                                ": expected a finite mass >= 0 and finite centre of mass and inertia");
  bodies_[static_cast<std::size_t>(body)].mass = mass;
}

void RobotModel::add_point(const std::string& name, const std::string& link, const Eigen::Vector3d& offset_m) {
  if (points_.count(name) != 0) {
    throw std::invalid_argument(source_file_ + ": point name '" + name + "' is already a point of model '" + name_ +
                                "'");
  }
  if (link_by_name_.count(name) != 0 && name != link) {
    throw std::invalid_argument(source_file_ + ": point name '" + name + "' is the name of another link of model '" +
                                name_ + "' than the one it is fixed on ('" + link +
                                "'), so the name would be ambiguous; a point may share only its own link's name");
  }
  if (!offset_m.allFinite()) {
    throw std::invalid_argument(source_file_ + ": point '" + name + "' has a non-finite offset");
  }
  const LinkFrame& frame = links_[static_cast<std::size_t>(link_index(link))];
  points_[name] = BodyPoint{frame.body, frame.in_body.apply(offset_m)};
}

BodyPoint RobotModel::point(const std::string& name) const {
  if (const auto it = points_.find(name); it != points_.end()) return it->second;
  const auto it = link_by_name_.find(name);
  if (it == link_by_name_.end()) {
    throw std::invalid_argument(source_file_ + ": '" + name + "' is neither a link nor a named point of model '" +
                                name_ + "'");
  }
  const LinkFrame& frame = links_[static_cast<std::size_t>(it->second)];
  return BodyPoint{frame.body, frame.in_body.translation_m};
}

Pose RobotModel::link_pose(int index, const Eigen::VectorXd& q) const {
  if (index < 0 || index >= static_cast<int>(links_.size()))
    throw std::invalid_argument("link_pose: link index out of range");
  if (q.size() != dof()) throw std::invalid_argument("link_pose: q must have dim dof");
  const LinkFrame& link = links_[static_cast<std::size_t>(index)];
  if (link.body < 0) return base_pose_ * link.in_body;
  DynamicsWorkspace ws(*this);
  forward_kinematics(*this, ws, q, Eigen::VectorXd::Zero(dof()));
  const BodyState& s = ws.bodies[static_cast<std::size_t>(link.body)];
  return Pose{s.rotation, s.origin_m} * link.in_body;
}

double RobotModel::total_mass_kg() const {
  double total = base_mass_.mass_kg;
  for (const auto& body : bodies_) total += body.mass.mass_kg;
  return total;
}

namespace {
template <typename Member>
Eigen::VectorXd collect(const std::vector<Body>& bodies, Member member) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(bodies.size()));
  for (std::size_t i = 0; i < bodies.size(); ++i) out[static_cast<Eigen::Index>(i)] = bodies[i].limits.*member;
  return out;
}
}  // namespace

Eigen::VectorXd RobotModel::lower_limits() const { return collect(bodies_, &JointLimits::lower); }
Eigen::VectorXd RobotModel::upper_limits() const { return collect(bodies_, &JointLimits::upper); }
Eigen::VectorXd RobotModel::velocity_limits() const { return collect(bodies_, &JointLimits::velocity); }
Eigen::VectorXd RobotModel::effort_limits() const { return collect(bodies_, &JointLimits::effort); }

ModelBuilder::ModelBuilder(std::string name, std::string source_file) {
  model_.name_ = std::move(name);
  model_.source_file_ = std::move(source_file);
}

int ModelBuilder::add_body(Body body) {
  const int index = model_.dof();
  if (body.parent < -1 || body.parent >= index) {
    throw std::invalid_argument(model_.source_file_ + ": body of joint '" + body.joint_name +
                                "' has a parent that is not an earlier body");
  }
  if (!model_.joint_by_name_.emplace(body.joint_name, index).second) {
    throw std::invalid_argument(model_.source_file_ + ": joint '" + body.joint_name + "' appears twice");
  }
  std::vector<int> supports{index};
  if (body.parent >= 0) {
    const auto& above = model_.supports_[static_cast<std::size_t>(body.parent)];
    supports.insert(supports.end(), above.begin(), above.end());
  }
  model_.supports_.push_back(std::move(supports));
  model_.bodies_.push_back(std::move(body));
  return index;
}

void ModelBuilder::set_base(MassProperties mass, std::vector<CollisionShape> shapes) {
  model_.base_mass_ = std::move(mass);
  model_.base_shapes_ = std::move(shapes);
}

void ModelBuilder::add_link(LinkFrame link) {
  const int index = static_cast<int>(model_.links_.size());
  if (!model_.link_by_name_.emplace(link.name, index).second) {
    throw std::invalid_argument(model_.source_file_ + ": link '" + link.name + "' appears twice");
  }
  model_.links_.push_back(std::move(link));
}

void ModelBuilder::add_locked(LockedJoint joint) { model_.locked_.push_back(std::move(joint)); }

void ModelBuilder::set_load_time(double seconds) { model_.load_time_s_ = seconds; }

void ModelBuilder::set_load_report(LoadReport report) { model_.report_ = std::move(report); }

RobotModel ModelBuilder::finish() { return std::move(model_); }

}  // namespace safeprio::engine
