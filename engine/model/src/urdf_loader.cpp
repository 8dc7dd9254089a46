#include "safeprio/engine/model/urdf_loader.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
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

  void visit(const urdf::Link& link, int body, const Pose& in_body) {
    Part part;
    part.link = link.name;
    part.body = body;
    part.in_body = in_body;
    part.mass = link_mass(link, in_body);
    if (options_.load_collision) part.shapes = link_shapes(link, in_body);
    if (body >= 0) {
      Body& b = bodies_[static_cast<std::size_t>(body)];
      accumulate(b.mass, part.mass);
      b.shapes.insert(b.shapes.end(), part.shapes.begin(), part.shapes.end());
    }
    parts_.push_back(std::move(part));
    for (const auto& joint_ptr : link.child_joints) {
      const urdf::Joint& joint = *joint_ptr;
      const auto child = std::find_if(link.child_links.begin(), link.child_links.end(),
                                      [&](const auto& l) { return l->name == joint.child_link_name; });
      if (child == link.child_links.end()) fail("joint '" + joint.name + "': child link not found");
      const Pose origin = in_body * to_pose(joint.parent_to_joint_origin_transform);
      if (joint.type == urdf::Joint::FIXED) {
        visit(**child, body, origin);
        continue;
      }
      if (!is_movable(joint)) {
        fail("joint '" + joint.name + "' has type '" + joint_type_name(joint.type) +
             "'; expected revolute, continuous, prismatic or fixed");
      }
      const Eigen::Vector3d axis = to_eigen(joint.axis);
      if (!(axis.norm() > 1e-9) || !axis.allFinite()) fail("joint '" + joint.name + "': <axis> is zero or not finite");
      const Eigen::Vector3d unit_axis = axis.normalized();
      if (actuated(joint.name)) {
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
        visit(**child, static_cast<int>(bodies_.size()) - 1, Pose{});
      } else {
        const auto it = options_.locked_positions.find(joint.name);
        const double value = it == options_.locked_positions.end() ? 0.0 : it->second;
        locked_.push_back(LockedJoint{joint.name, value});
        Pose motion;
        if (joint.type == urdf::Joint::PRISMATIC) {
          motion.translation_m = unit_axis * value;
        } else {
          motion.rotation = Eigen::AngleAxisd(value, unit_axis).toRotationMatrix();
        }
        visit(**child, body, origin * motion);
      }
    }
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

  MassProperties link_mass(const urdf::Link& link, const Pose& in_body) const {
    MassProperties out;
    if (!link.inertial) return out;
    const urdf::Inertial& in = *link.inertial;
    const std::string where = "link '" + link.name + "' <inertial>: ";
    if (!std::isfinite(in.mass) || in.mass < 0.0) fail(where + "mass must be finite and >= 0, got " + std::to_string(in.mass));
    Eigen::Matrix3d inertia;
    inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    if (!inertia.allFinite()) fail(where + "inertia is not finite");
    const Eigen::Vector3d principal = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(inertia).eigenvalues();
    // Relative tolerance: CAD exports round the six entries to ~6 digits.
    const double tolerance = 1e-6 * std::max(principal.cwiseAbs().maxCoeff(), 1e-12);
    if (principal.minCoeff() < -tolerance) {
      fail(where + "inertia is not positive semi-definite (principal moments " + vector_text(principal) + ")");
    }
    if (principal[0] + principal[1] < principal[2] - tolerance) {
      fail(where + "inertia violates the triangle inequality I1 + I2 >= I3 (principal moments " +
           vector_text(principal) + ")");
    }
    if (in.mass == 0.0 && principal.maxCoeff() > 0.0) fail(where + "inertia given for zero mass");
    const Pose frame = in_body * to_pose(in.origin);
    out.mass_kg = in.mass;
    out.com_m = frame.translation_m;
    // The inertial frame may be rotated: express the tensor in body axes.
    out.inertia_kgm2 = frame.rotation * inertia * frame.rotation.transpose();
    return out;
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

  void mesh_shape(const urdf::Mesh& mesh, const std::string& where, CollisionShape& shape) {
    const std::string context = where + " <mesh filename=\"" + mesh.filename + "\">";
    const std::string path = resolve_mesh_uri(mesh.filename, base_dir_, options_, label_ + ": " + context);
    const Eigen::Vector3d scale = to_eigen(mesh.scale);
    if (!scale.allFinite() || (scale.array() == 0.0).any()) fail(context + ": scale must be finite and non-zero");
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
      fail("the mass matrix at q = 0 is singular: some joint moves no inertia about its axis");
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
  if (path.filename() == package && fs::is_directory(path)) return path.string();
  if (fs::is_directory(path / package)) return (path / package).string();
  return {};
}

}  // namespace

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
  if (uri.rfind(file_scheme, 0) == 0) return uri.substr(file_scheme.size());
  if (uri.rfind(package_scheme, 0) != 0) {
    const fs::path path(uri);
    return path.is_absolute() ? path.string() : (fs::path(base_dir) / path).string();
  }
  const std::string rest = uri.substr(package_scheme.size());
  const auto slash = rest.find('/');
  const std::string package = rest.substr(0, slash);
  const std::string relative = slash == std::string::npos ? std::string() : rest.substr(slash + 1);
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
  }
  if (root.empty()) {
    throw ModelError(context + ": package '" + package + "' is not known (searched " + searched +
                     "); give --package " + package + "=DIR or set SAFEPRIO_PACKAGE_PATH");
  }
  return (fs::path(root) / relative).string();
}

RobotModel load_urdf_string(const std::string& xml, const std::string& label, const std::string& base_dir,
                            const LoadOptions& options) {
  return Loader(label, base_dir, options).load(xml);
}

RobotModel load_urdf(const std::string& path, const LoadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelError(path + ": cannot open the URDF file");
  std::ostringstream text;
  text << in.rdbuf();
  const fs::path base = fs::absolute(fs::path(path)).parent_path();
  return load_urdf_string(text.str(), path, base.string(), options);
}

}  // namespace safeprio::engine
