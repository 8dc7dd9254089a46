#include "safeprio/engine/scenario/scenario.hpp"

#include "safeprio/engine/scenario/balance.hpp"
#include "safeprio/engine/scenario/schema.hpp"

#include <Eigen/Geometry>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr long kMostInteger = std::numeric_limits<int>::max();

// Size limits: far above any real scenario (the bundled ones are < 10 kB with
// up to 5 tasks), low enough that a wrong file is refused at once instead of
// costing minutes and gigabytes in the YAML parser.
constexpr std::uintmax_t kMostScenarioBytes = 4u << 20;
// YAML nodes as a reader sees them: an alias (*name) counts as many nodes as
// its anchor's subtree, each time it is used. A chain of aliases that doubles
// at every step (an "alias bomb") fits in a few hundred bytes and expands to
// billions of nodes; the bundled scenarios have fewer than 1000, and the
// largest valid one (100000 parameters in optimizer.start) about 100000.
constexpr std::size_t kMostYamlNodes = 1000000;
// Nesting depth of maps and lists. The deepest valid key of a scenario is
// about 6 levels down; an anchor used inside its own subtree (`a: &x [*x]`)
// nests without end, and each level costs the walks below a stack frame.
constexpr std::size_t kMostYamlDepth = 64;
constexpr std::size_t kMostTasks = 1000;
constexpr std::size_t kMostObstacles = 10000;
constexpr std::size_t kMostPoints = 10000;
constexpr std::size_t kMostFitnessTerms = 1000;
constexpr long kMostRbfPerTask = 1000;
constexpr int kMostParameters = 100000;
constexpr long kMostRepetitions = 100000;
constexpr long kMostDegreesOfFreedom = 1000;  // as the URDF loader's actuated joints
// One rollout simulates duration / dt control steps: 10^8 steps are about
// 28 simulated hours at 1 ms, hours of wall time per rollout.
constexpr double kMostSteps = 1e8;

// Reads one YAML document with messages "LABEL:LINE: KEY.PATH: what".
class Reader {
 public:
  Reader(std::string label, std::string base_dir) : label_(std::move(label)), base_dir_(std::move(base_dir)) {}

  [[noreturn]] void fail(const YAML::Node& node, const std::string& path, const std::string& what) const {
    std::string where = label_;
    if (node.IsDefined() && node.Mark().line >= 0) where += ":" + std::to_string(node.Mark().line + 1);
    throw ScenarioError(where + ": " + (path.empty() ? std::string("(top level)") : path) + ": " + what);
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  // A mapping's key as text (a list or mapping used as a key is refused).
  std::string key_text(const YAML::Node& key, const std::string& path) const {
    if (!key.IsScalar()) fail(key, path, "expected a plain key (a name), got a list or mapping as a key");
    return key.Scalar();
  }

  // Rejects keys outside `allowed`, suggesting the nearest one.
  // and duplicate keys (yaml-cpp would keep the first silently).
  void check_keys(const YAML::Node& map, const std::string& path, const std::vector<std::string>& allowed) const {
    if (!map.IsMap()) fail(map, path, "expected a mapping");
    std::map<std::string, int> lines;
    for (const auto& item : map) {
      const auto key = key_text(item.first, path);
      const auto [first, fresh] = lines.emplace(key, item.first.Mark().line + 1);
      if (!fresh)
        fail(item.first, join(path, key), "duplicate key (first given at line " + std::to_string(first->second) + ")");
      if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
      std::string best;
      int best_distance = std::numeric_limits<int>::max();
      for (const auto& candidate : allowed) {
        const int d = edit_distance(key, candidate);
        if (d < best_distance) best_distance = d, best = candidate;
      }
      std::string message = "unknown key '" + key + "'";
      if (!best.empty() && best_distance <= std::max<int>(2, static_cast<int>(key.size()) / 3))
        message += " (did you mean '" + best + "'?)";
      std::string all;
      for (const auto& a : allowed) all += (all.empty() ? "" : ", ") + a;
      fail(item.first, join(path, key), message + "; valid keys: " + all);
    }
  }

  YAML::Node require(const YAML::Node& map, const std::string& path, const std::string& key) const {
    const YAML::Node node = map[key];
    if (!node.IsDefined() || node.IsNull()) fail(map, join(path, key), "missing required key");
    return node;
  }

  // A finite number (`allow_infinity`: also .inf, for "no limit").
  double number(const YAML::Node& node, const std::string& path, bool allow_infinity = false) const {
    if (!node.IsScalar()) fail(node, path, "expected a number");
    const std::string text = node.Scalar();
    if (text == "-.inf" || text == "-inf") fail(node, path, "expected a finite number, got '" + text + "'");
    if (text == ".inf" || text == "inf") {
      if (allow_infinity) return std::numeric_limits<double>::infinity();
      fail(node, path, "expected a finite number, got '" + text + "'");
    }
    double value = 0.0;
    try {
      std::size_t used = 0;
      value = std::stod(text, &used);
      if (used != text.size()) throw std::invalid_argument(text);
    } catch (const std::out_of_range&) {
      fail(node, path, "expected a finite number, got '" + text + "' (out of the double range)");
    } catch (const std::exception&) {
      fail(node, path, "expected a number, got '" + text + "'");
    }
    if (!std::isfinite(value)) fail(node, path, "expected a finite number, got '" + text + "'");
    return value;
  }

  double number(const YAML::Node& map, const std::string& path, const std::string& key, double fallback,
                bool allow_infinity = false) const {
    const YAML::Node node = map[key];
    return node.IsDefined() ? number(node, join(path, key), allow_infinity) : fallback;
  }

  double positive(const YAML::Node& map, const std::string& path, const std::string& key, double fallback,
                  bool allow_infinity = false) const {
    const double value = number(map, path, key, fallback, allow_infinity);
    if (!(value > 0.0)) fail(map[key], join(path, key), "expected a positive number, got " + std::to_string(value));
    return value;
  }

  // An integer in [min_value, max_value]; the limit is named when exceeded.
  long integer(const YAML::Node& node, const std::string& path, long min_value, long max_value = kMostInteger) const {
    const double value = number(node, path);
    if (value != std::floor(value) || std::abs(value) > 9e15)
      fail(node, path, "expected an integer, got '" + node.Scalar() + "'");
    if (value < static_cast<double>(min_value))
      fail(node, path, "expected an integer >= " + std::to_string(min_value) + ", got " + node.Scalar());
    if (value > static_cast<double>(max_value))
      fail(node, path, "expected an integer <= " + std::to_string(max_value) + ", got " + node.Scalar());
    return static_cast<long>(value);
  }

  long integer(const YAML::Node& map, const std::string& path, const std::string& key, long fallback,
               long min_value, long max_value = kMostInteger) const {
    const YAML::Node node = map[key];
    return node.IsDefined() ? integer(node, join(path, key), min_value, max_value) : fallback;
  }

  // An unsigned 64-bit integer in decimal digits, exactly (a seed: no
  // rounding through double, no wrap of -1).
  std::uint64_t unsigned_integer(const YAML::Node& map, const std::string& path, const std::string& key,
                                 std::uint64_t fallback) const {
    const YAML::Node node = map[key];
    if (!node.IsDefined()) return fallback;
    const std::string p = join(path, key);
    if (!node.IsScalar()) fail(node, p, "expected an integer from 0 to 18446744073709551615");
    const std::string digits = node.Scalar();
    const bool ok = !digits.empty() && digits.size() <= 20 &&
                    std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; });
    errno = 0;
    const unsigned long long value = ok ? std::strtoull(digits.c_str(), nullptr, 10) : 0;
    if (!ok || errno == ERANGE)
      fail(node, p, "expected an integer from 0 to 18446744073709551615, got '" + digits + "'");
    return value;
  }

  // Lists longer than `most` are refused before anything is built from them.
  void check_count(const YAML::Node& node, const std::string& path, std::size_t most, const std::string& what) const {
    if (node.IsDefined() && node.IsSequence() && node.size() > most)
      fail(node, path, std::to_string(node.size()) + " " + what + "; at most " + std::to_string(most));
  }

  bool boolean(const YAML::Node& map, const std::string& path, const std::string& key, bool fallback) const {
    const YAML::Node node = map[key];
    if (!node.IsDefined()) return fallback;
    const std::string text = node.IsScalar() ? node.Scalar() : std::string();
    if (text == "true") return true;
    if (text == "false") return false;
    fail(node, join(path, key), "expected true or false");
  }

  std::string text(const YAML::Node& node, const std::string& path) const {
    if (!node.IsScalar()) fail(node, path, "expected a string");
    return node.Scalar();
  }

  std::string text(const YAML::Node& map, const std::string& path, const std::string& key,
                   const std::string& fallback) const {
    const YAML::Node node = map[key];
    return node.IsDefined() ? text(node, join(path, key)) : fallback;
  }

  // A number broadcast to `size`, or a list of exactly `size` numbers (size < 0: any).
  Eigen::VectorXd vector(const YAML::Node& node, const std::string& path, int size, bool allow_scalar = false) const {
    if (node.IsScalar() && allow_scalar && size > 0) return Eigen::VectorXd::Constant(size, number(node, path));
    if (!node.IsSequence()) fail(node, path, size > 0 ? "expected a list of " + std::to_string(size) + " numbers" : "expected a list of numbers");
    if (size >= 0 && static_cast<int>(node.size()) != size)
      fail(node, path, "expected " + std::to_string(size) + " values, got " + std::to_string(node.size()));
    Eigen::VectorXd v(static_cast<Eigen::Index>(node.size()));
    for (std::size_t i = 0; i < node.size(); ++i)
      v(static_cast<Eigen::Index>(i)) = number(node[i], path + "[" + std::to_string(i) + "]");
    return v;
  }

  // `key` in SI units or `key_deg` in degrees (exactly one of them); empty if neither.
  Eigen::VectorXd angles(const YAML::Node& map, const std::string& path, const std::string& key, int size,
                         bool allow_scalar = false) const {
    const YAML::Node si = map[key];
    const YAML::Node deg = map[key + "_deg"];
    if (si.IsDefined() && deg.IsDefined()) fail(deg, join(path, key + "_deg"), "give either '" + key + "' or '" + key + "_deg', not both");
    if (si.IsDefined()) return vector(si, join(path, key), size, allow_scalar);
    if (deg.IsDefined()) return kDegToRad * vector(deg, join(path, key + "_deg"), size, allow_scalar);
    return {};
  }

  // A value spelled as in `table` (schema.hpp); absent: `fallback`.
  template <class E, std::size_t N>
  E choice(const YAML::Node& map, const std::string& path, const std::string& key,
           const schema::Spelling<E> (&table)[N], E fallback) const {
    const YAML::Node node = map[key];
    if (!node.IsDefined()) return fallback;
    const std::string spelled = text(node, join(path, key));
    if (const auto value = schema::parse(table, spelled)) return *value;
    fail(node, join(path, key), "expected " + schema::choices(table) + ", got '" + spelled + "'");
  }

  // Rejects keys outside the schema's mapping `section` (schema.hpp).
  void check_section(const YAML::Node& map, const std::string& path, const std::string& section) const {
    check_keys(map, path, schema::keys_of(section));
  }

  std::vector<std::string> strings(const YAML::Node& node, const std::string& path) const {
    if (!node.IsSequence()) fail(node, path, "expected a list of names");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < node.size(); ++i) out.push_back(text(node[i], path + "[" + std::to_string(i) + "]"));
    return out;
  }

  std::string path_of(const YAML::Node& node, const std::string& path) const {
    const fs::path p(text(node, path));
    return (p.is_absolute() ? p : fs::path(base_dir_) / p).lexically_normal().string();
  }

  const std::string& label() const { return label_; }

 private:
  std::string label_;
  std::string base_dir_;
};

RobotSpec parse_robot(const Reader& r, const YAML::Node& node) {
  const std::string path = "robot";
  r.check_section(node, path, "robot");
  RobotSpec robot;
  robot.urdf = r.path_of(r.require(node, path, "urdf"), "robot.urdf");
  // The non-throwing overload: a path the OS rejects (too long, a component
  // that is not a directory) is reported like a missing file, not thrown raw.
  std::error_code error;
  if (!fs::exists(robot.urdf, error))
    r.fail(node["urdf"], "robot.urdf",
           (error ? "cannot access (" + error.message() + "): " : "file not found: ") + robot.urdf);
  if (const auto packages = node["packages"]; packages.IsDefined()) {
    if (!packages.IsMap()) r.fail(packages, "robot.packages", "expected a mapping NAME: DIR");
    for (const auto& item : packages) {
      const std::string name = r.key_text(item.first, "robot.packages");
      robot.packages[name] = r.path_of(item.second, "robot.packages." + name);
    }
  }
  if (const auto joints = node["actuated_joints"]; joints.IsDefined())
    robot.actuated_joints = r.strings(joints, "robot.actuated_joints");
  if (const auto locked = node["locked_joints"]; locked.IsDefined()) {
    if (!locked.IsMap()) r.fail(locked, "robot.locked_joints", "expected a mapping JOINT: POSITION_RAD");
    for (const auto& item : locked) {
      const auto name = r.key_text(item.first, "robot.locked_joints");
      robot.locked_positions[name] = r.number(item.second, "robot.locked_joints." + name);
    }
  }
  robot.inertia = r.choice(node, path, "inertia", schema::kInertiaPolicies, InertiaPolicy::kStrict);
  robot.world_frame = r.text(node, path, "world_frame", "");
  if (const auto base = node["base"]; base.IsDefined()) {
    const std::string b = "robot.base";
    if (base.IsScalar()) {  // the short form `base: floating` (or fixed): the type, at the identity pose
      const std::string spelled = r.text(base, b);
      const auto type = schema::parse(schema::kBaseTypes, spelled);
      if (!type)
        r.fail(base, b, "expected " + schema::choices(schema::kBaseTypes) +
                            " or a mapping {type, xyz, rpy_deg | quaternion_xyzw}, got '" + spelled + "'");
      robot.base_type = *type;
    } else {
    r.check_section(base, b, "robot.base");
    robot.base_type = r.choice(base, b, "type", schema::kBaseTypes, BaseType::kFixed);
    if (base["xyz"].IsDefined()) robot.base.xyz_m = r.vector(base["xyz"], b + ".xyz", 3);
    const YAML::Node rpy = base["rpy_deg"], quaternion = base["quaternion_xyzw"];
    if (rpy.IsDefined() && quaternion.IsDefined())
      r.fail(quaternion, b + ".quaternion_xyzw", "give either rpy_deg or quaternion_xyzw, not both");
    if (rpy.IsDefined()) {
      const Pose pose{rotation_from_rpy(kDegToRad * r.vector(rpy, b + ".rpy_deg", 3)), robot.base.xyz_m};
      robot.base = PoseSpec::from(pose);
    }
    if (quaternion.IsDefined()) {
      robot.base.quaternion_xyzw = r.vector(quaternion, b + ".quaternion_xyzw", 4);
      if (std::abs(robot.base.quaternion_xyzw.norm() - 1.0) > 1e-6)
        r.fail(quaternion, b + ".quaternion_xyzw",
               "expected a unit quaternion [x, y, z, w], got norm " + std::to_string(robot.base.quaternion_xyzw.norm()));
    }
    }
  }
  if (const auto points = node["points"]; points.IsDefined()) {
    if (!points.IsSequence()) r.fail(points, "robot.points", "expected a list of {name, link, offset}");
    r.check_count(points, "robot.points", kMostPoints, "points");
    for (std::size_t i = 0; i < points.size(); ++i) {
      const std::string p = "robot.points[" + std::to_string(i) + "]";
      r.check_section(points[i], p, "robot.points[]");
      PointSpec point;
      point.name = r.text(r.require(points[i], p, "name"), p + ".name");
      point.link = r.text(r.require(points[i], p, "link"), p + ".link");
      if (points[i]["offset"].IsDefined()) point.offset_m = r.vector(points[i]["offset"], p + ".offset", 3);
      robot.points.push_back(point);
    }
  }
  return robot;
}

TaskSpec parse_task(const Reader& r, const YAML::Node& node, std::size_t index, int dof) {
  TaskSpec task;
  task.key = "tasks[" + std::to_string(index) + "]";
  const std::string& p = task.key;
  r.check_section(node, p, "tasks[]");
  task.name = r.text(r.require(node, p, "name"), p + ".name");
  r.require(node, p, "type");
  task.type = r.choice(node, p, "type", schema::kTaskTypes, TaskType::kCartesianPosition);
  if (task.type == TaskType::kCartesianPosition) {
    task.frame = r.text(r.require(node, p, "frame"), p + ".frame");
    task.target = r.vector(r.require(node, p, "target"), p + ".target", 3);
  } else if (task.type == TaskType::kCartesianOrientation) {
    task.frame = r.text(r.require(node, p, "frame"), p + ".frame");
    task.target = r.angles(node, p, "target", 3);
    if (task.target.size() == 0)
      r.fail(node, p + ".target", "missing required key (target: roll, pitch, yaw in rad, or target_deg)");
  } else if (task.type == TaskType::kCenterOfMass) {
    if (node["frame"].IsDefined()) r.fail(node["frame"], p + ".frame", "a center_of_mass task has no frame");
    task.target = r.vector(r.require(node, p, "target"), p + ".target", 3);
  } else {
    if (node["frame"].IsDefined()) r.fail(node["frame"], p + ".frame", "a posture task has no frame");
    task.target = r.angles(node, p, "target", dof);
    if (task.target.size() == 0) r.fail(node, p + ".target", "missing required key (target in rad or target_deg)");
  }
  const int rows = static_cast<int>(task.target.size());
  task.kp = r.vector(r.require(node, p, "kp"), p + ".kp", rows, true);
  task.kd = r.vector(r.require(node, p, "kd"), p + ".kd", rows, true);
  if ((task.kp.array() < 0).any()) r.fail(node["kp"], p + ".kp", "gains must be >= 0");
  if ((task.kd.array() < 0).any()) r.fail(node["kd"], p + ".kd", "gains must be >= 0");
  task.torque.lambda = r.number(node, p, "lambda", 0.0);
  if (!(task.torque.lambda >= 0.0)) r.fail(node["lambda"], p + ".lambda", "expected a number >= 0");
  try {
    task.torque.metric = control::parse_metric(r.text(node, p, "metric", "authors"));
  } catch (const std::invalid_argument& e) {
    r.fail(node["metric"], p + ".metric", e.what());
  }
  task.torque.pinv_tolerance = r.number(node, p, "pinv_tolerance", task.torque.pinv_tolerance);
  if (!(task.torque.pinv_tolerance > 0.0 && task.torque.pinv_tolerance < 1.0))
    r.fail(node["pinv_tolerance"], p + ".pinv_tolerance", "expected a number in (0, 1)");
  return task;
}

Obstacle parse_obstacle(const Reader& r, const YAML::Node& node, std::size_t index) {
  const std::string p = "obstacles[" + std::to_string(index) + "]";
  r.check_section(node, p, "obstacles[]");
  const std::string name = r.text(r.require(node, p, "name"), p + ".name");
  r.require(node, p, "type");
  const ObstacleType type = r.choice(node, p, "type", schema::kObstacleTypes, ObstacleType::kBox);
  if (type == ObstacleType::kBox) {
    Pose pose;
    pose.translation_m = r.vector(r.require(node, p, "center"), p + ".center", 3);
    if (node["rpy_deg"].IsDefined()) {
      const Eigen::Vector3d rpy = kDegToRad * r.vector(node["rpy_deg"], p + ".rpy_deg", 3);
      pose.rotation = rotation_from_rpy(rpy);
    }
    const Eigen::Vector3d half = r.vector(r.require(node, p, "half_extents"), p + ".half_extents", 3);
    if ((half.array() <= 0).any()) r.fail(node["half_extents"], p + ".half_extents", "half extents must be > 0 m");
    return Obstacle::box(name, pose, half);
  }
  if (type == ObstacleType::kSphere) {
    const Eigen::Vector3d centre = r.vector(r.require(node, p, "center"), p + ".center", 3);
    return Obstacle::sphere(name, centre, r.positive(node, p, "radius", 0.0));
  }
  const Eigen::Vector3d normal = r.vector(r.require(node, p, "normal"), p + ".normal", 3);
  if (normal.norm() == 0.0) r.fail(node["normal"], p + ".normal", "normal must not be zero");
  return Obstacle::plane(name, normal, r.number(node, p, "offset", 0.0));
}

ConstraintSpec parse_constraints(const Reader& r, const YAML::Node& node, int dof) {
  const std::string p = "constraints";
  r.check_section(node, p, "constraints");
  ConstraintSpec c;
  c.aggregation = r.choice(node, p, "aggregation", schema::kAggregations, c.aggregation);
  c.sample_stride = static_cast<int>(r.integer(node, p, "sample_stride", 10, 1, kMostInteger));

  // Each limit block: `false` (off), `true` (URDF limits) or a mapping with
  // overrides; an absent block takes `fallback`. Empty optional = off.
  auto block = [&](const std::string& key, bool fallback) -> std::optional<YAML::Node> {
    const YAML::Node b = node[key];
    if (!b.IsDefined()) return fallback ? std::optional<YAML::Node>(YAML::Node(YAML::NodeType::Map)) : std::nullopt;
    if (b.IsScalar()) {
      if (b.Scalar() == "true") return YAML::Node(YAML::NodeType::Map);
      if (b.Scalar() == "false") return std::nullopt;
      r.fail(b, p + "." + key, "expected true, false or a mapping");
    }
    r.check_section(b, p + "." + key, p + "." + key);
    return b;
  };
  const auto position = block("joint_position", true);
  c.joint_position = position.has_value();
  if (position) {
    c.joint_lower = r.angles(*position, p + ".joint_position", "lower", dof, true);
    c.joint_upper = r.angles(*position, p + ".joint_position", "upper", dof, true);
    if (c.joint_lower.size() == dof && c.joint_upper.size() == dof)
      for (int i = 0; i < dof; ++i)
        if (c.joint_lower(i) > c.joint_upper(i))
          r.fail(*position, p + ".joint_position",
                 "lower[" + std::to_string(i) + "] is above upper[" + std::to_string(i) + "]");
  }
  const auto velocity = block("joint_velocity", false);
  c.joint_velocity = velocity.has_value();
  if (velocity) {
    c.velocity_limits = r.angles(*velocity, p + ".joint_velocity", "limits", dof, true);
    if ((c.velocity_limits.array() <= 0).any()) r.fail(*velocity, p + ".joint_velocity.limits", "limits must be > 0");
  }
  const auto torque = block("torque", true);
  c.torque = torque.has_value();
  if (torque && (*torque)["limits"].IsDefined()) {
    c.torque_limits = r.vector((*torque)["limits"], p + ".torque.limits", dof, true);
    if ((c.torque_limits.array() <= 0).any()) r.fail(*torque, p + ".torque.limits", "limits must be > 0 N m");
  }
  if (const auto balance = block("balance", false)) {
    // Read here; parse_scenario checks it against the base and the feet.
    const std::string bp = p + ".balance";
    BalanceSpec& b = c.balance;
    b.enabled = true;
    const auto at_least_zero = [&](const std::string& key, double fallback, const char* unit) {
      const double value = r.number(*balance, bp, key, fallback);
      if (!(value >= 0.0))
        r.fail((*balance)[key], bp + "." + key, std::string("expected a number >= 0 ") + unit + ", got " + (*balance)[key].Scalar());
      return value;
    };
    b.cop_margin_m = at_least_zero("cop_margin", b.cop_margin_m, "m");
    b.friction_cone = r.boolean(*balance, bp, "friction_cone", b.friction_cone);
    b.min_normal_force_N = at_least_zero("min_normal_force", b.min_normal_force_N, "N");
    b.com_margin_m = at_least_zero("com_margin", b.com_margin_m, "m");
    if ((*balance)["min_base_height"].IsDefined()) b.min_base_height_m = r.number(*balance, bp, "min_base_height", 0.0);
  }
  if (const YAML::Node b = node["obstacle_distance"]; b.IsDefined()) {
    const std::string d = p + ".obstacle_distance";
    if (!b.IsMap()) r.fail(b, d, "expected a mapping (check_points, links, clearance, link_clearance, self_collision)");
    r.check_section(b, d, "constraints.obstacle_distance");
    if (b["check_points"].IsDefined()) {
      c.check_points = r.strings(b["check_points"], d + ".check_points");
      r.check_count(b["check_points"], d + ".check_points", kMostPoints, "check points");
    }
    const auto distance = [&](const YAML::Node& map, const std::string& path, const std::string& key, double fallback) {
      const double value = r.number(map, path, key, fallback);
      if (!(value >= 0.0)) r.fail(map[key], path + "." + key, "expected a distance >= 0 m, got " + map[key].Scalar());
      return value;
    };
    c.clearance_m = distance(b, d, "clearance", 0.01);
    if (const YAML::Node links = b["links"]; links.IsDefined()) {
      if (links.IsScalar() && links.Scalar() == "all") {
        c.all_links = true;
      } else if (links.IsScalar() && links.Scalar() == "none") {
        // check points (or self-collision) only
      } else {
        if (!links.IsSequence() || links.size() == 0)
          r.fail(links, d + ".links", "expected 'all', 'none' or a non-empty list of link names");
        c.links = r.strings(links, d + ".links");
        r.check_count(links, d + ".links", kMostPoints, "links");
      }
    } else if (c.check_points.empty()) {
      c.all_links = true;  // the safe default: the whole robot
    }
    if (const YAML::Node per = b["link_clearance"]; per.IsDefined()) {
      if (!c.has_links()) r.fail(per, d + ".link_clearance", "given without links");
      if (per.IsScalar()) c.link_clearance_all_m = distance(b, d, "link_clearance", 0.0);
      else if (!per.IsMap()) r.fail(per, d + ".link_clearance", "expected a distance (m) or a mapping LINK: CLEARANCE_M");
      if (per.IsMap())
        for (const auto& item : per) {
          const auto name = r.key_text(item.first, d + ".link_clearance");
          c.link_clearance_m[name] = distance(per, d + ".link_clearance", name, 0.0);
        }
    }
    if (const YAML::Node self = b["self_collision"]; self.IsDefined()) {
      const std::string sp = d + ".self_collision";
      if (self.IsScalar() && (self.Scalar() == "true" || self.Scalar() == "false")) {
        c.self_collision = self.Scalar() == "true";
      } else {
        if (!self.IsMap()) r.fail(self, sp, "expected true, false or a mapping (clearance, exclude)");
        r.check_section(self, sp, "constraints.obstacle_distance.self_collision");
        c.self_collision = true;
        c.self_clearance_m = distance(self, sp, "clearance", c.self_clearance_m);
        if (const YAML::Node exclude = self["exclude"]; exclude.IsDefined()) {
          if (!exclude.IsSequence()) r.fail(exclude, sp + ".exclude", "expected a list of [link, link] pairs");
          for (std::size_t i = 0; i < exclude.size(); ++i) {
            const std::string ip = sp + ".exclude[" + std::to_string(i) + "]";
            if (!exclude[i].IsSequence() || exclude[i].size() != 2) r.fail(exclude[i], ip, "expected a pair [link, link]");
            const auto pair = r.strings(exclude[i], ip);
            c.self_exclude.emplace_back(pair[0], pair[1]);
          }
        }
      }
    }
  }
  return c;
}

FitnessSpec parse_fitness(const Reader& r, const YAML::Node& node) {
  const std::string p = "fitness";
  r.check_section(node, p, "fitness");
  FitnessSpec f;
  f.stride = static_cast<int>(r.integer(node, p, "stride", 10, 1));
  const YAML::Node terms = r.require(node, p, "terms");
  if (!terms.IsSequence() || terms.size() == 0) r.fail(terms, p + ".terms", "expected a non-empty list of terms");
  r.check_count(terms, p + ".terms", kMostFitnessTerms, "terms");
  for (std::size_t i = 0; i < terms.size(); ++i) {
    const std::string tp = p + ".terms[" + std::to_string(i) + "]";
    r.check_section(terms[i], tp, "fitness.terms[]");
    FitnessTerm term;
    r.require(terms[i], tp, "type");
    term.type = r.choice(terms[i], tp, "type", schema::kFitnessTermTypes, term.type);
    if (term.type == FitnessTermType::kTracking) {
      if (terms[i]["task"].IsDefined() == terms[i]["tasks"].IsDefined())
        r.fail(terms[i], tp, "a tracking term takes either task (one name) or tasks (a list of names)");
      if (terms[i]["task"].IsDefined()) term.tasks = {r.text(terms[i]["task"], tp + ".task")};
      else term.tasks = r.strings(terms[i]["tasks"], tp + ".tasks");
      if (term.tasks.empty()) r.fail(terms[i]["tasks"], tp + ".tasks", "expected at least one task name");
      term.norm = r.choice(terms[i], tp, "norm", schema::kErrorNorms, ErrorNorm::kL1);
    } else if (terms[i]["task"].IsDefined() || terms[i]["tasks"].IsDefined() || terms[i]["norm"].IsDefined()) {
      r.fail(terms[i], tp, "an effort term (Σ‖u‖²) takes no task, tasks or norm");
    }
    term.stride = static_cast<int>(r.integer(terms[i], tp, "stride", f.stride, 1));
    term.weight = r.number(terms[i], tp, "weight", 1.0);
    if (!(term.weight >= 0.0)) r.fail(terms[i]["weight"], tp + ".weight", "expected a number >= 0");
    term.clip = r.positive(terms[i], tp, "clip", std::numeric_limits<double>::infinity(), true);
    term.scale = r.positive(terms[i], tp, "scale", 1.0);
    f.terms.push_back(term);
  }
  return f;
}

// contacts: the ground and the feet of a floating base.
// disturbances: pushes on links (forces in world axes, for a while).
std::vector<DisturbanceSpec> parse_disturbances(const Reader& r, const YAML::Node& node) {
  if (!node.IsSequence()) r.fail(node, "disturbances", "expected a list of {link, force, point, start, duration}");
  r.check_count(node, "disturbances", kMostObstacles, "disturbances");
  std::vector<DisturbanceSpec> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string d = "disturbances[" + std::to_string(i) + "]";
    r.check_section(node[i], d, "disturbances[]");
    DisturbanceSpec push;
    push.link = r.text(r.require(node[i], d, "link"), d + ".link");
    push.force_N = r.vector(r.require(node[i], d, "force"), d + ".force", 3);
    if (node[i]["point"].IsDefined()) push.point_m = r.vector(node[i]["point"], d + ".point", 3);
    push.start_s = r.number(r.require(node[i], d, "start"), d + ".start");
    if (!(push.start_s >= 0.0)) r.fail(node[i]["start"], d + ".start", "expected a time >= 0 s");
    r.require(node[i], d, "duration");
    push.duration_s = r.positive(node[i], d, "duration", 0.0);
    out.push_back(push);
  }
  return out;
}

ContactSpec parse_contacts(const Reader& r, const YAML::Node& node) {
  const std::string p = "contacts";
  r.check_section(node, p, "contacts");
  const YAML::Node feet = r.require(node, p, "feet");
  ContactSpec c;
  if (!feet.IsSequence() || feet.size() == 0) r.fail(feet, p + ".feet", "expected a list of {frame, size}");
  r.check_count(feet, p + ".feet", static_cast<std::size_t>(kMostFeet), "feet");
  for (std::size_t i = 0; i < feet.size(); ++i) {
    const std::string f = p + ".feet[" + std::to_string(i) + "]";
    r.check_section(feet[i], f, "contacts.feet[]");
    FootSpec foot;
    foot.frame = r.text(r.require(feet[i], f, "frame"), f + ".frame");
    foot.size_m = r.vector(r.require(feet[i], f, "size"), f + ".size", 3);
    if (!((foot.size_m.array() > 0.0).all()))
      r.fail(feet[i]["size"], f + ".size", "expected three positive lengths [x, y, z] in m");
    c.feet.push_back(foot);
  }
  c.friction = r.positive(node, p, "friction", c.friction);
  c.ground_height_m = r.number(node, p, "ground_height", c.ground_height_m);
  return c;
}

EpisodeSpec parse_episode(const Reader& r, const YAML::Node& node) {
  const std::string p = "episode";
  r.check_section(node, p, "episode");
  EpisodeSpec e;
  e.duration_s = r.positive(node, p, "duration", e.duration_s);
  e.dt_s = r.positive(node, p, "dt", e.dt_s);
  if (e.dt_s > e.duration_s) r.fail(node["dt"], p + ".dt", "dt must not exceed the duration");
  if (e.duration_s / e.dt_s > kMostSteps) {
    std::ostringstream what;
    what << "duration " << e.duration_s << " s at dt " << e.dt_s << " s is " << e.duration_s / e.dt_s
         << " control steps per rollout; at most " << kMostSteps << " (duration <= " << kMostSteps * e.dt_s
         << " s at this dt)";
    r.fail(node["duration"].IsDefined() ? node["duration"] : node["dt"],
           p + (node["duration"].IsDefined() ? ".duration" : ".dt"), what.str());
  }
  e.divergence_velocity = r.positive(node, p, "divergence_velocity", e.divergence_velocity);
  e.stop_at_first_violation = r.boolean(node, p, "stop_at_first_violation", e.stop_at_first_violation);
  return e;
}

OptimizerSpec parse_optimizer(const Reader& r, const YAML::Node& node, int n_params) {
  const std::string p = "optimizer";
  r.check_section(node, p, "optimizer");
  OptimizerSpec o;
  o.algorithm = r.text(node, p, "algorithm", o.algorithm);
  o.budget = r.integer(node, p, "budget", o.budget, 1);
  o.exploration = r.positive(node, p, "exploration", o.exploration);
  if (node["start"].IsDefined()) o.start = r.vector(node["start"], p + ".start", n_params, true);
  else o.start = Eigen::VectorXd::Zero(n_params);
  if (const YAML::Node options = node["options"]; options.IsDefined()) {
    if (!options.IsMap()) r.fail(options, p + ".options", "expected a mapping");
    for (const auto& item : options) {
      const auto key = r.key_text(item.first, p + ".options");
      if (item.second.IsSequence()) {
        // A list of parameter vectors (e.g. safe_seeds of the safe methods).
        nlohmann::json rows = nlohmann::json::array();
        for (std::size_t i = 0; i < item.second.size(); ++i) {
          const YAML::Node row = item.second[i];
          const std::string where = p + ".options." + key + "[" + std::to_string(i) + "]";
          if (!row.IsSequence()) r.fail(row, where, "expected a list of numbers");
          nlohmann::json values = nlohmann::json::array();
          for (std::size_t k = 0; k < row.size(); ++k) {
            double number = 0.0;
            if (!row[k].IsScalar() || !YAML::convert<double>::decode(row[k], number))
              r.fail(row[k], where, "expected a number");
            values.push_back(number);
          }
          rows.push_back(std::move(values));
        }
        o.options[key] = std::move(rows);
        continue;
      }
      if (!item.second.IsScalar()) r.fail(item.second, p + ".options." + key, "expected a scalar or a list of lists of numbers");
      const std::string value = item.second.Scalar();
      if (value == "true" || value == "false") o.options[key] = value == "true";
      else {
        try {
          std::size_t used = 0;
          const double number = std::stod(value, &used);
          if (used == value.size()) o.options[key] = number;
          else o.options[key] = value;
        } catch (const std::exception&) {
          o.options[key] = value;
        }
      }
    }
  }
  return o;
}

RobustnessSpec parse_robustness(const Reader& r, const YAML::Node& node) {
  const std::string p = "robustness";
  r.check_section(node, p, "robustness");
  RobustnessSpec b;
  b.present = true;
  b.rollouts = static_cast<int>(r.integer(node, p, "rollouts", b.rollouts, 1, kMostRepetitions));
  b.seed = r.unsigned_integer(node, p, "seed", 1);
  b.fitness = r.choice(node, p, "fitness", schema::kFitnessAggregations, b.fitness);
  b.level = r.number(node, p, "level", b.level);
  if (!(b.level > 0.0 && b.level <= 1.0)) r.fail(node["level"], p + ".level", "expected a level in (0, 1]");
  b.chunk = static_cast<int>(r.integer(node, p, "chunk", b.chunk, 1));
  auto non_negative = [&](const std::string& key, double fallback) {
    const double value = r.number(node, p, key, fallback);
    if (!(value >= 0.0)) r.fail(node[key], p + "." + key, "expected a number >= 0");
    return value;
  };
  auto range = [&](const std::string& key) -> Eigen::Vector2d {
    if (!node[key].IsDefined()) return Eigen::Vector2d::Zero();
    const Eigen::VectorXd v = r.vector(node[key], p + "." + key, 2);
    if (!(v(0) >= 0.0 && v(0) <= v(1))) r.fail(node[key], p + "." + key, "expected [lo, hi] with 0 <= lo <= hi");
    return v;
  };
  b.mass = non_negative("mass", 0.0);
  if (!(b.mass < 1.0)) r.fail(node["mass"], p + ".mass", "expected a relative mass range in [0, 1)");
  b.com_m = non_negative("com", 0.0);
  b.damping_Nms = range("damping");
  b.friction_Nm = range("friction");
  b.friction_velocity_radps = r.positive(node, p, "friction_velocity", b.friction_velocity_radps);
  const Eigen::VectorXd q0 = r.angles(node, p, "q0", 1, true);
  if (q0.size() == 1) {
    b.q0_rad = q0(0);
    if (!(b.q0_rad >= 0.0)) r.fail(node[node["q0"].IsDefined() ? "q0" : "q0_deg"], p + ".q0", "expected a number >= 0");
  }
  b.target_m = non_negative("target", 0.0);
  b.torque_noise_Nm = non_negative("torque_noise", 0.0);
  b.delay = non_negative("delay", 0.0);
  if (!(b.delay <= 1.0)) r.fail(node["delay"], p + ".delay", "expected a probability in [0, 1]");
  b.obstacle_m = non_negative("obstacles", 0.0);
  return b;
}

// The line of every key and list item below `node`, by key path.
// Walks the document as the reader will, aliases expanded, and stops at the
// node that exceeds kMostYamlNodes: the walk costs at most that many steps
// however far the aliases would expand.
// It also stops at the node nested deeper than kMostYamlDepth, so that no walk
// of the document (this one, record_lines, the section readers) can exhaust
// the stack, whatever an anchor refers to.
void check_node_count(const Reader& r, const YAML::Node& node, std::vector<std::string>& path, std::size_t& count) {
  const auto key_path = [&path] {
    std::string key;
    for (const auto& part : path) key += (key.empty() || part.front() == '[' ? "" : ".") + part;
    return key;
  };
  if (++count > kMostYamlNodes)
    r.fail(node, key_path(),
           "the document expands to more than " + std::to_string(kMostYamlNodes) +
               " YAML nodes (an alias counts once per use: nested aliases multiply); a scenario may have at most " +
               std::to_string(kMostYamlNodes));
  if (path.size() > kMostYamlDepth)
    r.fail(node, key_path(),
           "maps and lists nested more than " + std::to_string(kMostYamlDepth) +
               " levels deep (an anchor used inside its own value, as in `a: &x [*x]`, nests without end); a "
               "scenario may nest at most " +
               std::to_string(kMostYamlDepth));
  if (node.IsMap()) {
    for (const auto& item : node) {
      path.push_back(item.first.IsScalar() ? item.first.Scalar() : std::string("?"));
      check_node_count(r, item.first, path, count);
      check_node_count(r, item.second, path, count);
      path.pop_back();
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      path.push_back("[" + std::to_string(i) + "]");
      check_node_count(r, node[i], path, count);
      path.pop_back();
    }
  }
}

void record_lines(const YAML::Node& node, const std::string& path, std::map<std::string, int>& lines) {
  if (node.IsMap()) {
    for (const auto& item : node) {
      if (!item.first.IsScalar()) continue;
      const std::string key = path.empty() ? item.first.Scalar() : path + "." + item.first.Scalar();
      lines.emplace(key, item.first.Mark().line + 1);
      record_lines(item.second, key, lines);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      const std::string key = path + "[" + std::to_string(i) + "]";
      lines.emplace(key, node[i].Mark().line + 1);
      record_lines(node[i], key, lines);
    }
  }
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path + ": cannot open the scenario file");
  std::error_code error;
  if (const std::uintmax_t size = fs::file_size(path, error); !error && size > kMostScenarioBytes)
    throw ScenarioError(path + ": " + std::to_string(size) + " bytes; a scenario file may have at most " +
                        std::to_string(kMostScenarioBytes) + " bytes");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace

int EpisodeSpec::steps() const { return static_cast<int>(std::llround(duration_s / dt_s)); }

optimize::Bounds Scenario::bounds() const {
  const int n = parameter_count();
  return {Eigen::VectorXd::Constant(n, priorities.lower), Eigen::VectorXd::Constant(n, priorities.upper)};
}

std::string Scenario::error_prefix(const std::string& key) const {
  std::string where = source_file.empty() ? name : source_file;
  // The key itself, its `_deg` twin (q[6] given as q_deg), else the enclosing keys.
  for (std::string k = key; !k.empty();) {
    const std::size_t bracket = k.find('[', k.rfind('.') == std::string::npos ? 0 : k.rfind('.'));
    std::string twin = k;
    twin.insert(bracket == std::string::npos ? twin.size() : bracket, "_deg");
    const auto it = key_lines.count(k) ? key_lines.find(k) : key_lines.find(twin);
    if (it != key_lines.end()) {
      where += ":" + std::to_string(it->second);
      break;
    }
    const std::size_t cut = k.find_last_of(".[");
    k = cut == std::string::npos ? std::string() : k.substr(0, cut);
  }
  return where + ": " + key + ": ";
}

Eigen::Matrix3d rotation_from_rpy(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy(2), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy(1), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy(0), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Pose PoseSpec::pose() const {
  const Eigen::Quaterniond q(quaternion_xyzw(3), quaternion_xyzw(0), quaternion_xyzw(1), quaternion_xyzw(2));
  return Pose{q.normalized().toRotationMatrix(), xyz_m};
}

PoseSpec PoseSpec::from(const Pose& pose) {
  const Eigen::Quaterniond q(pose.rotation);
  PoseSpec out;
  out.xyz_m = pose.translation_m;
  out.quaternion_xyzw = q.w() < 0.0 ? Eigen::Vector4d(-q.x(), -q.y(), -q.z(), -q.w()) : q.coeffs();
  return out;
}

const char* aggregation_name(Aggregation aggregation) { return schema::spell(schema::kAggregations, aggregation); }

const char* fitness_aggregation_name(FitnessAggregation aggregation) {
  return schema::spell(schema::kFitnessAggregations, aggregation);
}

int edit_distance(const std::string& a, const std::string& b) {
  std::vector<int> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= a.size(); ++i) {
    int diagonal = row[0];
    row[0] = static_cast<int>(i);
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const int substitution = diagonal + (a[i - 1] == b[j - 1] ? 0 : 1);
      diagonal = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, substitution});
    }
  }
  return row[b.size()];
}

Scenario parse_scenario(const std::string& yaml, const std::string& label, const std::string& base_dir) {
  const Reader r(label, base_dir);
  if (yaml.size() > kMostScenarioBytes)
    throw ScenarioError(label + ": " + std::to_string(yaml.size()) + " bytes; a scenario may have at most " +
                        std::to_string(kMostScenarioBytes) + " bytes");
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp's parser stops at its own depth limit with the message "bad file".
    throw ScenarioError(label + ":" + std::to_string(e.mark.line + 1) + ": maps and lists nested " +
                        std::to_string(e.depth()) + " levels deep or more; a scenario may nest at most " +
                        std::to_string(kMostYamlDepth));
  } catch (const YAML::Exception& e) {
    throw ScenarioError(label + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw ScenarioError(label + ": expected a YAML mapping at the top level");
  {
    std::vector<std::string> path;
    std::size_t count = 0;
    check_node_count(r, root, path, count);
  }
  r.check_section(root, "", "");
  Scenario s;
  s.source_file = label;
  record_lines(root, "", s.key_lines);
  s.name = r.text(root, "", "name", fs::path(label).stem().string());
  s.robot = parse_robot(r, r.require(root, "", "robot"));

  const YAML::Node initial = r.require(root, "", "initial_state");
  r.check_section(initial, "initial_state", "initial_state");
  for (const char* key : {"q", "q_deg"})
    r.check_count(initial[key], std::string("initial_state.") + key, kMostDegreesOfFreedom, "joint positions");
  s.q0 = r.angles(initial, "initial_state", "q", -1);
  if (s.q0.size() == 0) r.fail(initial, "initial_state.q", "missing required key (q in rad or q_deg)");
  const int dof = static_cast<int>(s.q0.size());
  // The velocities follow the positions' length: a wrong count names both.
  for (const char* key : {"qd", "qd_deg"}) {
    const YAML::Node qd = initial[key];
    const std::string q_key = initial["q"].IsDefined() ? "initial_state.q" : "initial_state.q_deg";
    if (qd.IsDefined() && qd.IsSequence() && static_cast<int>(qd.size()) != dof)
      r.fail(qd, std::string("initial_state.") + key,
             "expected " + std::to_string(dof) + " values (as many as " + q_key + " has), got " +
                 std::to_string(qd.size()));
  }
  s.qd0 = r.angles(initial, "initial_state", "qd", dof);
  if (s.qd0.size() == 0) s.qd0 = Eigen::VectorXd::Zero(dof);

  const YAML::Node tasks = r.require(root, "", "tasks");
  if (!tasks.IsSequence() || tasks.size() == 0) r.fail(tasks, "tasks", "expected a non-empty list of tasks");
  r.check_count(tasks, "tasks", kMostTasks, "tasks");
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    s.tasks.push_back(parse_task(r, tasks[i], i, dof));
    for (std::size_t j = 0; j < i; ++j)
      if (s.tasks[j].name == s.tasks[i].name) r.fail(tasks[i]["name"], s.tasks[i].key + ".name", "duplicate task name '" + s.tasks[i].name + "'");
  }

  if (const YAML::Node pr = root["priorities"]; pr.IsDefined()) {
    r.check_section(pr, "priorities", "priorities");
    s.priorities.rbf_per_task = static_cast<int>(r.integer(pr, "priorities", "rbf_per_task", 5, 1, kMostRbfPerTask));
    if (static_cast<long>(s.priorities.rbf_per_task) * static_cast<long>(s.tasks.size()) > kMostParameters)
      r.fail(pr["rbf_per_task"], "priorities.rbf_per_task",
             std::to_string(s.priorities.rbf_per_task) + " RBFs x " + std::to_string(s.tasks.size()) + " tasks = " +
                 std::to_string(static_cast<long>(s.priorities.rbf_per_task) * static_cast<long>(s.tasks.size())) +
                 " parameters; at most " + std::to_string(kMostParameters));
    if (pr["width"].IsDefined() && !(pr["width"].IsScalar() && pr["width"].Scalar() == "default"))
      s.priorities.width_s = r.positive(pr, "priorities", "width", 1.0);
    s.priorities.lower = r.number(pr, "priorities", "lower", s.priorities.lower);
    s.priorities.upper = r.number(pr, "priorities", "upper", s.priorities.upper);
    if (!(s.priorities.lower < s.priorities.upper)) r.fail(pr, "priorities", "expected lower < upper");
  }

  if (const YAML::Node obstacles = root["obstacles"]; obstacles.IsDefined()) {
    if (!obstacles.IsSequence()) r.fail(obstacles, "obstacles", "expected a list of obstacles");
    r.check_count(obstacles, "obstacles", kMostObstacles, "obstacles");
    for (std::size_t i = 0; i < obstacles.size(); ++i) s.obstacles.push_back(parse_obstacle(r, obstacles[i], i));
  }
  if (const YAML::Node contacts = root["contacts"]; contacts.IsDefined()) {
    if (s.robot.base_type != BaseType::kFloating)
      r.fail(contacts, "contacts", "ground and feet need a floating base (robot.base.type: floating)");
    s.contacts = parse_contacts(r, contacts);
  } else if (s.robot.base_type == BaseType::kFloating) {
    r.fail(root["robot"]["base"], "robot.base.type",
           "a floating base needs its feet and the ground: a contacts section {friction, ground_height, feet}");
  }
  if (const YAML::Node disturbances = root["disturbances"]; disturbances.IsDefined())
    s.disturbances = parse_disturbances(r, disturbances);
  s.constraints = parse_constraints(r, root["constraints"].IsDefined() ? root["constraints"] : YAML::Node(YAML::NodeType::Map), dof);
  if ((!s.constraints.check_points.empty() || (s.constraints.has_links() && !s.constraints.self_collision.value_or(false))) &&
      s.obstacles.empty())
    r.fail(root["constraints"]["obstacle_distance"], "constraints.obstacle_distance",
           std::string(s.constraints.check_points.empty() ? "links" : "check points") +
               " given but the scenario has no obstacles");
  if (s.constraints.balance.enabled) {
    const YAML::Node node = root["constraints"]["balance"];
    if (s.robot.base_type != BaseType::kFloating)
      r.fail(node, "constraints.balance",
             "balance constraints need a floating base standing on its feet (robot.base.type: floating and a "
             "contacts section); this robot's base is fixed");
    for (std::size_t i = 0; i < s.contacts.feet.size(); ++i) {
      const Eigen::Vector3d& size = s.contacts.feet[i].size_m;
      if (!(2.0 * s.constraints.balance.cop_margin_m < std::min(size.x(), size.y())))
        r.fail(node["cop_margin"].IsDefined() ? node["cop_margin"] : node, "constraints.balance.cop_margin",
               "expected a margin below half the sole's smaller length (" + std::to_string(0.5 * std::min(size.x(), size.y())) +
                   " m for contacts.feet[" + std::to_string(i) + "]), got " + std::to_string(s.constraints.balance.cop_margin_m));
    }
  }
  s.fitness = parse_fitness(r, r.require(root, "", "fitness"));
  for (std::size_t i = 0; i < s.fitness.terms.size(); ++i) {
    const FitnessTerm& term = s.fitness.terms[i];
    const YAML::Node node = root["fitness"]["terms"][i];
    const bool one = node["task"].IsDefined();
    for (std::size_t n = 0; n < term.tasks.size(); ++n) {
      const std::string& name = term.tasks[n];
      const auto it = std::find_if(s.tasks.begin(), s.tasks.end(), [&](const TaskSpec& t) { return t.name == name; });
      if (it == s.tasks.end() || it->type != TaskType::kCartesianPosition)
        r.fail(one ? node["task"] : node["tasks"][n],
               "fitness.terms[" + std::to_string(i) + "]." + (one ? "task" : "tasks[" + std::to_string(n) + "]"),
               "expected the name of a cartesian_position task, got '" + name + "'");
    }
  }
  s.episode = parse_episode(r, root["episode"].IsDefined() ? root["episode"] : YAML::Node(YAML::NodeType::Map));
  s.optimizer = parse_optimizer(r, root["optimizer"].IsDefined() ? root["optimizer"] : YAML::Node(YAML::NodeType::Map),
                                s.parameter_count());
  if (!s.bounds().contains(s.optimizer.start))
    r.fail(root["optimizer"]["start"], "optimizer.start",
           "start point outside the search box [" + std::to_string(s.priorities.lower) + ", " +
               std::to_string(s.priorities.upper) + "]");
  if (const YAML::Node robustness = root["robustness"]; robustness.IsDefined()) {
    if (s.robot.base_type == BaseType::kFloating)
      r.fail(robustness, "robustness",
             "a floating base runs the nominal robot only for now: no perturbed rollouts (remove robustness or use "
             "a fixed base)");
    s.robustness = parse_robustness(r, robustness);
  }
  s.repetitions = static_cast<int>(r.integer(root, "", "repetitions", 1, 1, kMostRepetitions));
  s.seed = r.unsigned_integer(root, "", "seed", 1);
  return s;
}

Scenario load_scenario(const std::string& path) {
  const std::string text = read_file(path);
  return parse_scenario(text, path, fs::absolute(path).parent_path().string());
}

}  // namespace safeprio::engine
