#include "safeprio/engine/model/urdf_loader.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>

#include "safeprio/engine/model/rigid_body_dynamics.hpp"

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;

// urdfdom reports its parse errors through console_bridge, not exceptions:
// collect them while parsing so that they end up in the ModelError.
class CollectingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages_ += (messages_.empty() ? "" : "; ") + text;
  }
  const std::string& messages() const { return messages_; }

 private:
  std::string messages_;
};

std::mutex& parser_mutex() {
  static std::mutex mutex;  // console_bridge's handler is process-wide
  return mutex;
}

Eigen::Vector3d to_eigen(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

Pose to_pose(const urdf::Pose& p) {
  double x, y, z, w;
  p.rotation.getQuaternion(x, y, z, w);
  Pose out;
  out.rotation = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  out.translation_m = to_eigen(p.position);
  return out;
}

std::string joint_type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

bool is_movable(const urdf::Joint& joint) {
  return joint.type == urdf::Joint::REVOLUTE || joint.type == urdf::Joint::CONTINUOUS ||
         joint.type == urdf::Joint::PRISMATIC;
}

// Combines mass properties expressed in the same frame.
void accumulate(MassProperties& total, const MassProperties& part) {
  const double mass = total.mass_kg + part.mass_kg;
  if (mass <= 0.0) return;
  const Eigen::Vector3d com = (total.mass_kg * total.com_m + part.mass_kg * part.com_m) / mass;
  auto shifted = [&com](const MassProperties& p) {
    const Eigen::Vector3d d = p.com_m - com;
    return Eigen::Matrix3d(p.inertia_kgm2 + p.mass_kg * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose()));
  };
  total.inertia_kgm2 = shifted(total) + shifted(part);
  total.mass_kg = mass;
  total.com_m = com;
}

class Loader {
 public:
  Loader(std::string label, std::string base_dir, const LoadOptions& options)
      : label_(std::move(label)), base_dir_(std::move(base_dir)), options_(options) {}

  RobotModel load(const std::string& xml) {
    const auto start = std::chrono::steady_clock::now();
    urdf::ModelInterfaceSharedPtr urdf = parse(xml);
    validate_selection(*urdf);
    ModelBuilder builder(urdf->getName(), label_);
    const urdf::Link& root = *urdf->getRoot();
    visit(root, -1, Pose{});
    // The dynamics check below builds an n × n mass matrix.
    constexpr std::size_t kMaxMovingBodies = 1000;
    if (bodies_.size() > kMaxMovingBodies)
      fail(std::to_string(bodies_.size()) + " actuated joints; at most " + std::to_string(kMaxMovingBodies) +
           " are supported");
    validate_body_inertias();
    note_merges();
    order_bodies();
    MassProperties base_mass;
    std::vector<CollisionShape> base_shapes;
    for (const auto& part : parts_) {
      if (part.body != -1) continue;
      accumulate(base_mass, part.mass);
      base_shapes.insert(base_shapes.end(), part.shapes.begin(), part.shapes.end());
    }
    builder.set_base(base_mass, std::move(base_shapes));
    for (const int dfs : order_) builder.add_body(std::move(bodies_[static_cast<std::size_t>(dfs)]));
    for (auto& part : parts_) {
      builder.add_link(LinkFrame{part.link, remap(part.body), part.in_body, part.mass.mass_kg});
    }
    for (auto& locked : locked_) builder.add_locked(locked);
    const auto elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    builder.set_load_time(elapsed);
    builder.set_load_report(std::move(report_));
    RobotModel model = builder.finish();
    check_mass_matrix(model);
    return model;
  }

 private:
  // One URDF link: where it sits on which (DFS-numbered) body.
  struct Part {
    std::string link;
    int body = -1;
    Pose in_body;
    MassProperties mass;  // in the body frame
    std::vector<CollisionShape> shapes;
    std::string unphysical;  // why the link's own tensor is not physical (judged on its body)
    std::string via;         // "fixed joint 'x'" or "locked joint 'x'" that merged it, empty for a body's own link
  };

  [[noreturn]] void fail(const std::string& what, const std::string& option = {}) const {
    throw ModelError(label_ + ": " + what, option);
  }

  urdf::ModelInterfaceSharedPtr parse(const std::string& xml) {
    std::lock_guard lock(parser_mutex());
    CollectingHandler handler;
    console_bridge::useOutputHandler(&handler);
    urdf::ModelInterfaceSharedPtr urdf;
    std::string exception_text;
    try {
      urdf = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      exception_text = e.what();
    }
    console_bridge::restorePreviousOutputHandler();
    if (!urdf) {
      std::string detail = handler.messages();
      if (!exception_text.empty()) detail += (detail.empty() ? "" : "; ") + exception_text;
      fail("not a valid URDF robot description (" + (detail.empty() ? std::string("urdfdom gave no reason") : detail) +
           ")");
    }
    if (!urdf->getRoot()) fail("URDF has no root link");
    return urdf;
  }

  void validate_selection(const urdf::ModelInterface& urdf) {
    std::set<std::string> seen;
    for (std::size_t i = 0; i < options_.actuated_joints.size(); ++i) {
      const std::string& name = options_.actuated_joints[i];
      const std::string option = "actuated_joints[" + std::to_string(i) + "]";
      const auto joint = urdf.getJoint(name);
      if (!joint) fail("joint '" + name + "' (selected as actuated) is not in the file", option);
      if (!is_movable(*joint)) {
        fail("joint '" + name + "' (selected as actuated) is of type '" + joint_type_name(joint->type) +
             "'; expected revolute, continuous or prismatic", option);
      }
      if (!seen.insert(name).second) fail("joint '" + name + "' is selected twice", option);
    }
    for (const auto& [name, value] : options_.locked_positions) {
      const std::string option = "locked_joints." + name;
      const auto joint = urdf.getJoint(name);
      if (!joint || !is_movable(*joint))
        fail("locked joint '" + name + "' is not a movable joint of the file", option);
      if (seen.count(name) != 0) fail("joint '" + name + "' is both actuated and locked", option);
      if (!std::isfinite(value)) fail("locked position of joint '" + name + "' is not finite", option);
    }
  }

  bool actuated(const std::string& joint) const {
    if (options_.actuated_joints.empty()) return true;
    for (const auto& name : options_.actuated_joints) {
      if (name == joint) return true;
    }
    return false;
  }

  // Depth first from `link` (on `body` at `in_body`), with an explicit stack
  // instead of recursion so that a chain of any length cannot overflow the
  // call stack. A joint is handled right before its child's subtree, in the
  // file's order: bodies are numbered depth first.
  void visit(const urdf::Link& link, int body, const Pose& in_body) {
    struct Pending {
      const urdf::Joint* joint;  // null: `link` itself
      const urdf::Link* parent;
      int body;
      Pose in_body;
      int clearance;  // the joint's entry in report_.clearances, or -1
    };
    std::vector<Pending> stack{{nullptr, &link, body, in_body, -1}};
    while (!stack.empty()) {
      const Pending next = stack.back();
      stack.pop_back();
      const urdf::Link* child = next.parent;
      int child_body = next.body;
      Pose child_pose = next.in_body;
      std::string via;
      if (next.joint != nullptr) {
        const urdf::Joint& joint = *next.joint;
        const auto found = std::find_if(next.parent->child_links.begin(), next.parent->child_links.end(),
                                        [&](const auto& l) { return l->name == joint.child_link_name; });
        if (found == next.parent->child_links.end()) fail("joint '" + joint.name + "': child link not found");
        child = found->get();
        via = enter_joint(joint, child_body, child_pose);
      }
      const std::vector<int> clearances = add_part(*child, child_body, child_pose, via, next.clearance);
      for (std::size_t i = child->child_joints.size(); i-- > 0;)
        stack.push_back({child->child_joints[i].get(), child, child_body, child_pose, clearances[i]});
    }
  }

  // One link on `body` at `in_body`, reached through `via` (empty: a body's
  // own link). Returns each child joint's entry in report_.clearances (-1
  // without --check).
  std::vector<int> add_part(const urdf::Link& link, int body, const Pose& in_body, const std::string& via,
                            int clearance) {
    Part part;
    part.link = link.name;
    part.body = body;
    part.in_body = in_body;
    part.via = via;
    part.mass = link_mass(link, in_body, body, part.unphysical);
    if (options_.load_collision) part.shapes = link_shapes(link, in_body);
    check_unused_meshes(link);
    // The incoming joint's origin is this link's origin.
    if (clearance >= 0) {
      report_.clearances[static_cast<std::size_t>(clearance)].child_distance_m =
          distance_to_shapes(part.shapes, in_body.translation_m);
    }
    std::vector<int> clearance_of(link.child_joints.size(), -1);
    if (options_.check) {
      for (std::size_t i = 0; i < link.child_joints.size(); ++i) {
        const auto& joint_ptr = link.child_joints[i];
        const Eigen::Vector3d origin = in_body.apply(to_eigen(joint_ptr->parent_to_joint_origin_transform.position));
        clearance_of[i] = static_cast<int>(report_.clearances.size());
        report_.clearances.push_back(JointClearance{joint_ptr->name, link.name, joint_ptr->child_link_name,
                                                    distance_to_shapes(part.shapes, origin), 0.0});
      }
    }
    if (body >= 0) {
      Body& b = bodies_[static_cast<std::size_t>(body)];
      accumulate(b.mass, part.mass);
      b.shapes.insert(b.shapes.end(), part.shapes.begin(), part.shapes.end());
    }
    parts_.push_back(std::move(part));
    return clearance_of;
  }

  // `joint` from a link on `body` at `in_body`: leaves in them where its
  // child link sits (a new body for an actuated joint) and returns how the
  // child was merged into its parent's body ("fixed joint 'j'", "locked joint
  // 'j'", or empty for a new body).
  std::string enter_joint(const urdf::Joint& joint, int& body, Pose& in_body) {
    const Pose origin = in_body * to_pose(joint.parent_to_joint_origin_transform);
    if (joint.type == urdf::Joint::FIXED) {
      in_body = origin;
      return "fixed joint '" + joint.name + "'";
    }
    if (!is_movable(joint)) {
      fail("joint '" + joint.name + "' has type '" + joint_type_name(joint.type) +
           "'; expected revolute, continuous, prismatic or fixed");
    }
    const Eigen::Vector3d axis = to_eigen(joint.axis);
    if (!(axis.norm() > 1e-9) || !axis.allFinite()) fail("joint '" + joint.name + "': <axis> is zero or not finite");
    const Eigen::Vector3d unit_axis = axis.normalized();
    if (joint.mimic && actuated(joint.name) && !options_.actuated_joints.empty()) {
      report_.ignored.push_back("joint '" + joint.name + "' mimics joint '" + joint.mimic->joint_name +
                                "' but is selected as actuated: it moves independently (no coupling simulated)");
    }
    if (actuated(joint.name) && !(joint.mimic && options_.actuated_joints.empty())) {
      Body b;
      b.joint_name = joint.name;
      b.link_name = joint.child_link_name;
      b.parent = body;
      b.type = joint.type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
      b.rotation_in_parent = origin.rotation;
      b.origin_in_parent_m = origin.translation_m;
      b.axis = unit_axis;
      b.limits = limits(joint);
      bodies_.push_back(std::move(b));
      body = static_cast<int>(bodies_.size()) - 1;
      in_body = Pose{};
      return {};
    }
    const double value = locked_position(joint);
    locked_.push_back(LockedJoint{joint.name, value});
    Pose motion;
    if (joint.type == urdf::Joint::PRISMATIC) {
      motion.translation_m = unit_axis * value;
    } else {
      motion.rotation = Eigen::AngleAxisd(value, unit_axis).toRotationMatrix();
    }
    in_body = origin * motion;
    return "locked joint '" + joint.name + "'";
  }

  // A locked joint's position: the given one, else for a mimic joint
  // offset + multiplier × its leader's locked position (0 when the leader is
  // actuated: its reference position), else 0.
  double locked_position(const urdf::Joint& joint) {
    if (const auto it = options_.locked_positions.find(joint.name); it != options_.locked_positions.end()) {
      return it->second;
    }
    if (!joint.mimic) return 0.0;
    const auto leader = options_.locked_positions.find(joint.mimic->joint_name);
    const double leader_position = leader == options_.locked_positions.end() ? 0.0 : leader->second;
    const double value = joint.mimic->offset + joint.mimic->multiplier * leader_position;
    std::ostringstream note;
    note << "joint '" << joint.name << "' mimics joint '" << joint.mimic->joint_name << "' (multiplier "
         << joint.mimic->multiplier << ", offset " << joint.mimic->offset << "): locked at " << value
         << "; safeprio simulates no joint coupling (select it with --joints / robot.actuated_joints to move it "
            "independently)";
    report_.ignored.push_back(note.str());
    return value;
  }

  static double distance_to_shapes(const std::vector<CollisionShape>& shapes, const Eigen::Vector3d& p_body) {
    double distance = std::numeric_limits<double>::infinity();
    for (const auto& shape : shapes) distance = std::min(distance, distance_to_shape(shape, p_body));
    return distance;
  }

  static double distance_to_shape(const CollisionShape& shape, const Eigen::Vector3d& p_body) {
    const Eigen::Vector3d p = shape.pose.inverse().apply(p_body);
    switch (shape.type) {
      case ShapeType::kSphere: return std::max(0.0, p.norm() - shape.radius_m);
      case ShapeType::kBox: return (p.cwiseAbs() - shape.half_extents_m).cwiseMax(0.0).norm();
      case ShapeType::kCylinder: {
        const double radial = std::max(0.0, std::hypot(p.x(), p.y()) - shape.radius_m);
        const double axial = std::max(0.0, std::abs(p.z()) - 0.5 * shape.length_m);
        return std::hypot(radial, axial);
      }
      case ShapeType::kConvexHull: return distance_to_hull(shape.vertices_m, p);
    }
    return std::numeric_limits<double>::infinity();
  }

  JointLimits limits(const urdf::Joint& joint) const {
    JointLimits out;
    const bool continuous = joint.type == urdf::Joint::CONTINUOUS;
    if (joint.limits) {
      out.lower = joint.limits->lower;
      out.upper = joint.limits->upper;
      out.velocity = joint.limits->velocity;
      out.effort = joint.limits->effort;
    } else if (!continuous) {
      fail("joint '" + joint.name + "' has no <limit> element; expected one for a " + joint_type_name(joint.type) +
           " joint");
    }
    if (continuous) {
      out.lower = -std::numeric_limits<double>::infinity();
      out.upper = std::numeric_limits<double>::infinity();
    } else if (!(out.lower <= out.upper)) {
      fail("joint '" + joint.name + "': <limit> lower > upper");
    }
    if (!(out.velocity >= 0.0) || !(out.effort >= 0.0)) {
      fail("joint '" + joint.name + "': <limit> velocity and effort must be non-negative");
    }
    return out;
  }

  // A link's mass properties in its body's frame. Only what no merging can
  // mend fails here; a non-physical tensor is noted in `unphysical` and
  // judged on the merged body (validate_body_inertias).
  MassProperties link_mass(const urdf::Link& link, const Pose& in_body, int body, std::string& unphysical) {
    MassProperties out;
    if (!link.inertial) return out;
    const urdf::Inertial& in = *link.inertial;
    const std::string where = "link '" + link.name + "' <inertial>: ";
    if (!std::isfinite(in.mass) || in.mass < 0.0) {
      fail(where + "mass must be finite and >= 0, got " + std::to_string(in.mass) + "; fix <mass value>");
    }
    Eigen::Matrix3d inertia;
    inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    if (!inertia.allFinite()) fail(where + "<inertia> is not finite; fix ixx..izz");
    if (in.mass == 0.0 && inertia.cwiseAbs().maxCoeff() > 0.0) {
      if (body < 0) {
        report_.ignored.push_back(where + "inertia given for zero mass on the fixed base: ignored (the base does not "
                                          "move; Bullet's convention for a fixed base)");
        return out;
      }
      if (options_.inertia == InertiaPolicy::kStrict) {
        fail(where + "inertia given for zero mass on a moving link; expected <mass value> > 0 or a zero <inertia>: "
                     "fix the file, or load with --inertia repair|warn (scenario robot.inertia) to ignore it");
      }
      report_.ignored.push_back(where + "inertia given for zero mass on a moving link: ignored");
      return out;
    }
    unphysical = tensor_problem(inertia, in.mass);
    const Pose frame = in_body * to_pose(in.origin);
    out.mass_kg = in.mass;
    out.com_m = frame.translation_m;
    // The inertial frame may be rotated: express the tensor in body axes.
    out.inertia_kgm2 = frame.rotation * inertia * frame.rotation.transpose();
    return out;
  }

  // Why a symmetric tensor is not a physical inertia, empty when it is. The
  // tolerance is relative, 1e-6 (CAD exports round the six entries to ~6
  // digits), of the largest principal moment or, for a tensor that is all but
  // zero (a point mass written with rounding noise), of m (1 mm)^2.
  static std::string tensor_problem(const Eigen::Matrix3d& inertia, double mass_kg) {
    const Eigen::Vector3d principal = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(inertia).eigenvalues();
    const double tolerance = 1e-6 * std::max({principal.cwiseAbs().maxCoeff(), mass_kg * 1e-6, 1e-12});
    if (principal.minCoeff() < -tolerance) {
      return "inertia is not positive semi-definite (principal moments " + vector_text(principal) + ")";
    }
    if (principal[0] + principal[1] < principal[2] - tolerance) {
      return "inertia violates the triangle inequality I1 + I2 >= I3 (principal moments " + vector_text(principal) +
             ")";
    }
    return {};
  }

  // The nearest physical tensor with the same principal axes: negative
  // principal moments raised to 0, then the two smaller ones raised equally
  // until I1 + I2 = I3.
  static Eigen::Matrix3d repaired_tensor(const Eigen::Matrix3d& inertia, Eigen::Vector3d& before,
                                         Eigen::Vector3d& after) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(inertia);
    before = solver.eigenvalues();
    after = before.cwiseMax(0.0);
    const double deficit = after[2] - after[0] - after[1];
    if (deficit > 0.0) {
      after[0] += 0.5 * deficit;
      after[1] += 0.5 * deficit;
    }
    const Eigen::Matrix3d axes = solver.eigenvectors();
    Eigen::Matrix3d out = axes * after.asDiagonal() * axes.transpose();
    return 0.5 * (out + out.transpose());
  }

  // Judges what is simulated: the merged tensor of every moving body.
  void validate_body_inertias() {
    for (std::size_t b = 0; b < bodies_.size(); ++b) {
      Body& body = bodies_[b];
      std::string links;
      std::string link_problems;
      for (const auto& part : parts_) {
        if (part.body != static_cast<int>(b)) continue;
        links += (links.empty() ? "'" : ", '") + part.link + "'";
        if (!part.unphysical.empty()) link_problems += "; link '" + part.link + "' alone: " + part.unphysical;
      }
      const std::string problem = body.mass.mass_kg > 0.0 ? tensor_problem(body.mass.inertia_kgm2, body.mass.mass_kg) : std::string();
      const std::string what = "body of joint '" + body.joint_name + "' (links " + links + ")";
      if (problem.empty()) {
        if (!link_problems.empty()) {
          report_.merged.push_back(what + " has a physical merged inertia although" + link_problems.substr(1));
        }
        continue;
      }
      switch (options_.inertia) {
        case InertiaPolicy::kStrict:
          fail(what + ": the merged " + problem + link_problems +
               "; fix the <inertia> of these links, or load with --inertia repair (scenario robot.inertia: repair) "
               "to make it physical");
        case InertiaPolicy::kRepair: {
          Eigen::Vector3d before, after;
          body.mass.inertia_kgm2 = repaired_tensor(body.mass.inertia_kgm2, before, after);
          report_.repaired.push_back(what + ": principal moments " + vector_text(before) + " -> " +
                                     vector_text(after) + " kg m^2 (" + problem + ")");
          break;
        }
        case InertiaPolicy::kWarn:
          report_.ignored.push_back(what + ": simulated as given although the merged " + problem);
          break;
      }
    }
    for (const auto& part : parts_) {
      if (part.body < 0 && !part.unphysical.empty()) {
        report_.ignored.push_back("link '" + part.link + "' on the fixed base: " + part.unphysical +
                                  " (the base does not move)");
      }
    }
  }

  void note_merges() {
    auto describe = [this](int body, const std::string& what) {
      std::string links;
      for (const auto& part : parts_) {
        if (part.body != body || part.via.empty()) continue;
        links += (links.empty() ? "" : ", ") + ("'" + part.link + "' (" + part.via + ")");
      }
      if (!links.empty()) report_.merged.push_back(what + " includes " + links);
    };
    describe(-1, "the fixed base");
    for (std::size_t b = 0; b < bodies_.size(); ++b) {
      describe(static_cast<int>(b), "body of joint '" + bodies_[b].joint_name + "'");
    }
  }

  static std::string vector_text(const Eigen::Vector3d& v) {
    std::ostringstream s;
    s << v[0] << ", " << v[1] << ", " << v[2];
    return s.str();
  }

  std::vector<CollisionShape> link_shapes(const urdf::Link& link, const Pose& in_body) {
    std::vector<CollisionShape> out;
    for (const auto& collision : link.collision_array) {
      if (!collision || !collision->geometry) continue;
      CollisionShape shape;
      shape.pose = in_body * to_pose(collision->origin);
      const std::string where = "link '" + link.name + "' <collision>";
      shape.source = where;
      const urdf::Geometry& geometry = *collision->geometry;
      switch (geometry.type) {
        case urdf::Geometry::BOX: {
          shape.type = ShapeType::kBox;
          shape.half_extents_m = 0.5 * to_eigen(static_cast<const urdf::Box&>(geometry).dim);
          if (!(shape.half_extents_m.array() > 0.0).all()) fail(where + ": <box> size must be positive");
          break;
        }
        case urdf::Geometry::SPHERE: {
          shape.type = ShapeType::kSphere;
          shape.radius_m = static_cast<const urdf::Sphere&>(geometry).radius;
          if (!(shape.radius_m > 0.0)) fail(where + ": <sphere> radius must be positive");
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& cylinder = static_cast<const urdf::Cylinder&>(geometry);
          shape.type = ShapeType::kCylinder;
          shape.radius_m = cylinder.radius;
          shape.length_m = cylinder.length;
          if (!(shape.radius_m > 0.0) || !(shape.length_m > 0.0)) {
            fail(where + ": <cylinder> radius and length must be positive");
          }
          break;
        }
        case urdf::Geometry::MESH: {
          const auto& mesh = static_cast<const urdf::Mesh&>(geometry);
          shape.type = ShapeType::kConvexHull;
          mesh_shape(mesh, where, shape);
          break;
        }
      }
      out.push_back(std::move(shape));
    }
    return out;
  }

  // One URDF, one verdict: every mesh the file names is read and checked,
  // whether or not this load needs it (the rollouts simulate no geometry, a
  // report draws it, `safeprio model` measures it), so that a broken file is
  // refused by every command alike. Collision meshes not loaded as shapes
  // and all visual meshes are read (vertices, triangles, finiteness) but not
  // kept; each file once per load.
  void check_unused_meshes(const urdf::Link& link) {
    auto check = [this, &link](const urdf::Geometry* geometry, const char* element) {
      if (geometry == nullptr || geometry->type != urdf::Geometry::MESH) return;
      const auto& mesh = static_cast<const urdf::Mesh&>(*geometry);
      const std::string where = "link '" + link.name + "' <" + element + ">";
      const auto [context, path, scale] = mesh_file(mesh, where);
      if (!checked_meshes_.insert(path).second) return;
      try {
        (void)load_mesh(path, scale);
      } catch (const std::invalid_argument& e) {
        fail(context + ": " + e.what());
      }
    };
    if (!options_.load_collision)
      for (const auto& collision : link.collision_array)
        if (collision) check(collision->geometry.get(), "collision");
    for (const auto& visual : link.visual_array)
      if (visual) check(visual->geometry.get(), "visual");
  }

  struct MeshFile {
    std::string context, path;
    Eigen::Vector3d scale;
  };
  // The mesh element's file, resolved, and its checked scale.
  MeshFile mesh_file(const urdf::Mesh& mesh, const std::string& where) const {
    const std::string context = where + " <mesh filename=\"" + mesh.filename + "\">";
    const std::string path = resolve_mesh_uri(mesh.filename, base_dir_, options_, label_ + ": " + context);
    const Eigen::Vector3d scale = to_eigen(mesh.scale);
    if (!scale.allFinite() || (scale.array() == 0.0).any()) fail(context + ": scale must be finite and non-zero");
    std::error_code error;
    if (!fs::exists(path, error) && !error)
      throw ModelError(label_ + ": " + context + ": mesh file '" + path + "' does not exist", {}, true);
    return {context, path, scale};
  }

  void mesh_shape(const urdf::Mesh& mesh, const std::string& where, CollisionShape& shape) {
    const auto [context, path, scale] = mesh_file(mesh, where);
    checked_meshes_.insert(path);
    std::ostringstream key;
    key << path << '|' << scale.x() << ',' << scale.y() << ',' << scale.z();
    auto cached = hull_cache_.find(key.str());
    if (cached == hull_cache_.end()) {
      MeshVertices vertices;
      try {
        vertices = load_mesh(path, scale);
      } catch (const std::invalid_argument& e) {
        fail(context + ": " + e.what());
      }
      CachedHull hull{reduce_hull(vertices.vertices_m, options_.hull), vertices.vertices_m.size()};
      cached = hull_cache_.emplace(key.str(), std::move(hull)).first;
    }
    shape.vertices_m = cached->second.hull.vertices_m;
    shape.full_hull_vertices = cached->second.hull.full_hull_vertices;
    shape.hull_error_m = cached->second.hull.error_m;
    shape.mesh_vertices = cached->second.mesh_vertices;
    shape.source = where + " " + path;
  }

  // DFS numbering → requested joint order, checking parents come first.
  void order_bodies() {
    const int n = static_cast<int>(bodies_.size());
    order_.clear();
    if (options_.actuated_joints.empty()) {
      for (int i = 0; i < n; ++i) order_.push_back(i);
    } else {
      for (const auto& name : options_.actuated_joints) {
        for (int i = 0; i < n; ++i) {
          if (bodies_[static_cast<std::size_t>(i)].joint_name == name) order_.push_back(i);
        }
      }
    }
    if (static_cast<int>(order_.size()) != n) fail("a selected joint is not reachable from the root link");
    rank_.assign(static_cast<std::size_t>(n), -1);
    for (int k = 0; k < n; ++k) rank_[static_cast<std::size_t>(order_[static_cast<std::size_t>(k)])] = k;
    for (int k = 0; k < n; ++k) {
      Body& b = bodies_[static_cast<std::size_t>(order_[static_cast<std::size_t>(k)])];
      const int parent = remap(b.parent);
      if (parent >= k) {
        fail("joint '" + b.joint_name + "' is listed before joint '" +
             bodies_[static_cast<std::size_t>(b.parent)].joint_name + "' that moves it; list parents first");
      }
      b.parent = parent;
    }
  }

  int remap(int dfs_body) const { return dfs_body < 0 ? -1 : rank_[static_cast<std::size_t>(dfs_body)]; }

  void check_mass_matrix(const RobotModel& model) const {
    const int n = model.dof();
    if (n == 0) return;
    for (const auto& body : model.bodies()) {
      if (!(body.mass.mass_kg > 0.0)) {
        fail("joint '" + body.joint_name + "' moves no mass (link '" + body.link_name +
             "' and the links fixed to it have no <inertial>); Bullet's articulated-body algorithm needs mass "
             "on every moving body");
      }
    }
    DynamicsWorkspace ws(model);
    forward_kinematics(model, ws, Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n));
    Eigen::MatrixXd mass(n, n);
    mass_matrix(model, ws, mass);
    Eigen::LDLT<Eigen::MatrixXd> ldlt(mass);
    const Eigen::VectorXd d = ldlt.vectorD();
    if (ldlt.info() != Eigen::Success || d.minCoeff() <= 1e-12 * std::max(1.0, d.maxCoeff())) {
      // M_ii is the inertia joint i moves about its axis: name the joints
      // for which it vanishes.
      std::string joints;
      for (int i = 0; i < n; ++i) {
        if (mass(i, i) <= 1e-12 * std::max(1.0, mass.diagonal().maxCoeff())) {
          joints += (joints.empty() ? " (joint '" : ", '") + model.body(i).joint_name + "'";
        }
      }
      fail("the mass matrix at q = 0 is singular: some joint moves no inertia about its axis" +
           (joints.empty() ? std::string() : joints + ")") +
           "; give the links it moves an <inertia> about that axis, or lock the joint (leave it out of --joints)");
    }
  }

  struct CachedHull {
    ReducedHull hull;
    std::size_t mesh_vertices = 0;
  };

  std::string label_;
  std::string base_dir_;
  const LoadOptions& options_;
  std::vector<Part> parts_;
  std::vector<Body> bodies_;  // DFS order
  std::vector<int> order_;    // final index → DFS index
  std::vector<int> rank_;     // DFS index → final index
  std::vector<LockedJoint> locked_;
  std::map<std::string, CachedHull> hull_cache_;
  std::set<std::string> checked_meshes_;
  LoadReport report_;
};

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream stream(text);
  while (std::getline(stream, item, separator)) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// ROS convention: DIR is the package itself when its last component is NAME,
// otherwise DIR/NAME is.
std::string find_in_dir(const std::string& dir, const std::string& package) {
  const fs::path path(dir);
  std::error_code error;  // an unusable DIR (too long, unreadable) holds no package
  if (path.filename() == package && fs::is_directory(path, error)) return path.string();
  if (fs::is_directory(path / package, error)) return (path / package).string();
  return {};
}

// RFC 3986 percent-decoding (`my%20meshes` → `my meshes`).
std::string percent_decoded(const std::string& text, const std::string& uri, const std::string& context) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      out += text[i];
      continue;
    }
    if (i + 2 >= text.size() || !std::isxdigit(static_cast<unsigned char>(text[i + 1])) ||
        !std::isxdigit(static_cast<unsigned char>(text[i + 2]))) {
      throw ModelError(context + ": URI '" + uri + "' has a malformed percent escape at offset " + std::to_string(i) +
                       "; expected %XX with two hex digits (write a literal % as %25)");
    }
    out += static_cast<char>(std::stoi(text.substr(i + 1, 2), nullptr, 16));
    i += 2;
  }
  return out;
}

}  // namespace

InertiaPolicy parse_inertia_policy(const std::string& text) {
  if (text == "strict") return InertiaPolicy::kStrict;
  if (text == "repair") return InertiaPolicy::kRepair;
  if (text == "warn") return InertiaPolicy::kWarn;
  throw std::invalid_argument("inertia policy '" + text + "': expected strict, repair or warn");
}

const char* inertia_policy_name(InertiaPolicy policy) {
  switch (policy) {
    case InertiaPolicy::kStrict: return "strict";
    case InertiaPolicy::kRepair: return "repair";
    case InertiaPolicy::kWarn: return "warn";
  }
  return "strict";
}

std::pair<std::string, std::string> parse_package_option(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw std::invalid_argument("package option '" + text + "': expected NAME=DIR");
  }
  return {text.substr(0, eq), text.substr(eq + 1)};
}

std::string resolve_mesh_uri(const std::string& uri, const std::string& base_dir, const LoadOptions& options,
                             const std::string& context) {
  const std::string package_scheme = "package://";
  const std::string file_scheme = "file://";
  auto relative_to_base = [&base_dir](const std::string& text) {
    const fs::path path(text);
    return path.is_absolute() ? path.string() : (fs::path(base_dir) / path).string();
  };
  if (uri.rfind(file_scheme, 0) == 0) {
    // file:///abs/path or file://localhost/abs/path; the non-standard
    // file://relative/path that some files use resolves like a relative path.
    std::string rest = uri.substr(file_scheme.size());
    if (rest.rfind("localhost/", 0) == 0) rest = rest.substr(std::string("localhost").size());
    return relative_to_base(percent_decoded(rest, uri, context));
  }
  if (uri.rfind(package_scheme, 0) != 0) return relative_to_base(uri);
  // package:///NAME/PATH (an empty authority, as some published files
  // write) reads as package://NAME/PATH, the way Pinocchio resolves it.
  std::string rest = uri.substr(package_scheme.size());
  rest.erase(0, std::min(rest.find_first_not_of('/'), rest.size()));
  const auto slash = rest.find('/');
  const std::string package = rest.substr(0, slash);
  if (package.empty()) {
    throw ModelError(context + ": URI '" + uri +
                     "' has no package name; expected package://NAME/PATH: write the package name after "
                     "package:// or give the mesh as a path relative to the URDF file");
  }
  const std::string relative =
      slash == std::string::npos ? std::string() : percent_decoded(rest.substr(slash + 1), uri, context);
  std::string root;
  if (const auto it = options.packages.find(package); it != options.packages.end()) root = it->second;
  std::string searched = "--package options";
  if (root.empty() && options.use_environment) {
    if (const char* env = std::getenv("SAFEPRIO_PACKAGE_PATH")) {
      searched += ", SAFEPRIO_PACKAGE_PATH=" + std::string(env);
      for (const auto& entry : split(env, ':')) {
        const auto eq = entry.find('=');
        if (eq != std::string::npos) {
          if (entry.substr(0, eq) == package) root = entry.substr(eq + 1);
        } else {
          root = find_in_dir(entry, package);
        }
        if (!root.empty()) break;
      }
    }
    if (const char* env = std::getenv("ROS_PACKAGE_PATH"); root.empty() && env != nullptr) {
      searched += ", ROS_PACKAGE_PATH=" + std::string(env);
      for (const auto& entry : split(env, ':')) {
        root = find_in_dir(entry, package);
        if (!root.empty()) break;
      }
    }
    if (const char* env = std::getenv("AMENT_PREFIX_PATH"); root.empty() && env != nullptr) {
      searched += ", AMENT_PREFIX_PATH=" + std::string(env) + " (PREFIX/share/NAME)";
      for (const auto& entry : split(env, ':')) {
        std::error_code error;
        if (fs::is_directory(fs::path(entry) / "share" / package, error)) root = (fs::path(entry) / "share" / package).string();
        if (!root.empty()) break;
      }
    }
  }
  if (root.empty()) {
    throw ModelError(context + ": package '" + package + "' of URI '" + uri + "' is not known (searched " + searched +
                     "); give --package " + package + "=DIR or set SAFEPRIO_PACKAGE_PATH, ROS_PACKAGE_PATH or "
                     "AMENT_PREFIX_PATH",
                     {}, true);
  }
  // A package's files are below its folder: a path that climbs out of it
  // (package://NAME/../../../etc/passwd) names some other file.
  const fs::path inside = fs::path(relative).lexically_normal();
  if (inside.is_absolute() || (!inside.empty() && *inside.begin() == ".."))
    throw ModelError(context + ": URI '" + uri + "' leaves its package '" + package + "' (" + root +
                     "): expected a path inside the package folder");
  return (fs::path(root) / relative).string();
}

namespace {

// urdfdom reads some numbers leniently (ixx="abc" or "nan" became a finite
// value): every number of the elements that carry physics is checked first,
// as text, with its line.
void check_numeric_attributes(const std::string& text, const std::string& label) {
  // Comments blanked (newlines kept, for the line numbers).
  std::string xml = text;
  for (std::size_t open = xml.find("<!--"); open != std::string::npos; open = xml.find("<!--", open)) {
    const std::size_t close = xml.find("-->", open + 4);
    const std::size_t stop = close == std::string::npos ? xml.size() : close + 3;
    for (std::size_t i = open; i < stop; ++i)
      if (xml[i] != '\n') xml[i] = ' ';
    open = stop;
  }
  static const std::regex tag(R"re(<(inertia|mass|limit|origin|axis|box|sphere|cylinder)\b([^>]*)>)re");
  static const std::regex attribute(R"re(([A-Za-z_]+)\s*=\s*("([^"]*)"|'([^']*)'))re");
  for (auto t = std::sregex_iterator(xml.begin(), xml.end(), tag); t != std::sregex_iterator(); ++t) {
    const std::string attributes = (*t)[2].str();
    for (auto a = std::sregex_iterator(attributes.begin(), attributes.end(), attribute); a != std::sregex_iterator(); ++a) {
      const std::string value = (*a)[3].matched ? (*a)[3].str() : (*a)[4].str();
      std::istringstream words(value);
      for (std::string word; words >> word;) {
        char* end = nullptr;
        const double x = std::strtod(word.c_str(), &end);
        if (end == word.c_str() + word.size() && std::isfinite(x)) continue;
        const auto line = 1 + std::count(xml.begin(), xml.begin() + t->position(), '\n');
        throw ModelError(label + ":" + std::to_string(line) + ": <" + (*t)[1].str() + " " + (*a)[1].str() + "=\"" +
                         value + "\">: expected finite numbers, got '" + word + "'");
      }
    }
  }
}

}  // namespace

RobotModel load_urdf_string(const std::string& xml, const std::string& label, const std::string& base_dir,
                            const LoadOptions& options) {
  check_numeric_attributes(xml, label);
  return Loader(label, base_dir, options).load(xml);
}

RobotModel load_urdf(const std::string& path, const LoadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelError(path + ": cannot open the URDF file", {}, !fs::exists(path));
  // Far above any robot's description (the iCub's is about 0.2 MB).
  constexpr std::uintmax_t kMaxBytes = 64u << 20;
  std::error_code error;
  if (const std::uintmax_t size = fs::file_size(path, error); !error && size > kMaxBytes)
    throw ModelError(path + ": " + std::to_string(size) + " bytes; a URDF file may have at most " +
                     std::to_string(kMaxBytes) + " bytes");
  std::ostringstream text;
  text << in.rdbuf();
  const fs::path base = fs::absolute(fs::path(path)).parent_path();
  return load_urdf_string(text.str(), path, base.string(), options);
}

}  // namespace safeprio::engine
