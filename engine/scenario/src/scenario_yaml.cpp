// The effective scenario written back as YAML (config.yaml of a run).
#include "safeprio/engine/scenario/scenario.hpp"
#include "safeprio/engine/scenario/schema.hpp"

#include <Eigen/Geometry>
#include <yaml-cpp/yaml.h>

#include <cmath>

namespace safeprio::engine {
namespace {

void put(YAML::Emitter& out, const Eigen::VectorXd& v) {
  out << YAML::Flow << YAML::BeginSeq;
  for (double x : v) out << x;
  out << YAML::EndSeq;
}

void put_number(YAML::Emitter& out, double x) {
  if (std::isinf(x)) out << (x > 0 ? ".inf" : "-.inf");
  else out << x;
}

}  // namespace

std::string to_yaml(const Scenario& s) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << s.name;
  out << YAML::Key << "robot" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "urdf" << YAML::Value << s.robot.urdf;
  if (!s.robot.packages.empty()) {
    out << YAML::Key << "packages" << YAML::Value << YAML::BeginMap;
    for (const auto& [name, dir] : s.robot.packages) out << YAML::Key << name << YAML::Value << dir;
    out << YAML::EndMap;
  }
  if (!s.robot.actuated_joints.empty())
    out << YAML::Key << "actuated_joints" << YAML::Value << YAML::Flow << s.robot.actuated_joints;
  if (!s.robot.locked_positions.empty()) {
    out << YAML::Key << "locked_joints" << YAML::Value << YAML::BeginMap;
    for (const auto& [name, q] : s.robot.locked_positions) out << YAML::Key << name << YAML::Value << q;
    out << YAML::EndMap;
  }
  if (s.robot.inertia != InertiaPolicy::kStrict)
    out << YAML::Key << "inertia" << YAML::Value << schema::spell(schema::kInertiaPolicies, s.robot.inertia);
  if (!s.robot.points.empty()) {
    out << YAML::Key << "points" << YAML::Value << YAML::BeginSeq;
    for (const auto& p : s.robot.points) {
      out << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << p.name << YAML::Key << "link"
          << YAML::Value << p.link << YAML::Key << "offset" << YAML::Value;
      put(out, p.offset_m);
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }
  if (!s.robot.world_frame.empty()) out << YAML::Key << "world_frame" << YAML::Value << s.robot.world_frame;
  if (!s.robot.base.is_identity() || s.robot.base_type != BaseType::kFixed) {
    out << YAML::Key << "base" << YAML::Value << YAML::Flow << YAML::BeginMap;
    if (s.robot.base_type != BaseType::kFixed)
      out << YAML::Key << "type" << YAML::Value << schema::spell(schema::kBaseTypes, s.robot.base_type);
    out << YAML::Key << "xyz" << YAML::Value;
    put(out, s.robot.base.xyz_m);
    out << YAML::Key << "quaternion_xyzw" << YAML::Value;
    put(out, s.robot.base.quaternion_xyzw);
    out << YAML::EndMap;
  }
  out << YAML::EndMap;

  out << YAML::Key << "initial_state" << YAML::Value << YAML::BeginMap << YAML::Key << "q" << YAML::Value;
  put(out, s.q0);
  out << YAML::Key << "qd" << YAML::Value;
  put(out, s.qd0);
  out << YAML::EndMap;

  out << YAML::Key << "tasks" << YAML::Value << YAML::BeginSeq;
  for (const auto& t : s.tasks) {
    out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << t.name;
    out << YAML::Key << "type" << YAML::Value
        << schema::spell(schema::kTaskTypes, t.type);
    if (!t.frame.empty()) out << YAML::Key << "frame" << YAML::Value << t.frame;
    out << YAML::Key << "target" << YAML::Value;
    put(out, t.target);
    out << YAML::Key << "kp" << YAML::Value;
    put(out, t.kp);
    out << YAML::Key << "kd" << YAML::Value;
    put(out, t.kd);
    out << YAML::Key << "lambda" << YAML::Value << t.torque.lambda;
    out << YAML::Key << "metric" << YAML::Value << control::metric_name(t.torque.metric);
    out << YAML::Key << "pinv_tolerance" << YAML::Value << t.torque.pinv_tolerance;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;

  out << YAML::Key << "priorities" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "rbf_per_task" << YAML::Value << s.priorities.rbf_per_task;
  out << YAML::Key << "width" << YAML::Value;
  if (s.priorities.width_s > 0) out << s.priorities.width_s;
  else out << "default";
  out << YAML::Key << "lower" << YAML::Value << s.priorities.lower;
  out << YAML::Key << "upper" << YAML::Value << s.priorities.upper << YAML::EndMap;

  if (!s.contacts.feet.empty()) {
    out << YAML::Key << "contacts" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "friction" << YAML::Value << s.contacts.friction;
    out << YAML::Key << "ground_height" << YAML::Value << s.contacts.ground_height_m;
    out << YAML::Key << "feet" << YAML::Value << YAML::BeginSeq;
    for (const auto& foot : s.contacts.feet) {
      out << YAML::Flow << YAML::BeginMap << YAML::Key << "frame" << YAML::Value << foot.frame << YAML::Key << "size"
          << YAML::Value;
      put(out, foot.size_m);
      out << YAML::EndMap;
    }
    out << YAML::EndSeq << YAML::EndMap;
  }

  if (!s.disturbances.empty()) {
    out << YAML::Key << "disturbances" << YAML::Value << YAML::BeginSeq;
    for (const auto& d : s.disturbances) {
      out << YAML::Flow << YAML::BeginMap << YAML::Key << "link" << YAML::Value << d.link << YAML::Key << "force"
          << YAML::Value;
      put(out, d.force_N);
      out << YAML::Key << "point" << YAML::Value;
      put(out, d.point_m);
      out << YAML::Key << "start" << YAML::Value << d.start_s << YAML::Key << "duration" << YAML::Value << d.duration_s
          << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }

  if (!s.obstacles.empty()) {
    out << YAML::Key << "obstacles" << YAML::Value << YAML::BeginSeq;
    for (const auto& o : s.obstacles) {
      out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << o.name << YAML::Key << "type" << YAML::Value
          << schema::spell(schema::kObstacleTypes, o.type);
      if (o.type == ObstacleType::kPlane) {
        out << YAML::Key << "normal" << YAML::Value;
        put(out, o.normal);
        out << YAML::Key << "offset" << YAML::Value << o.offset_m;
      } else {
        out << YAML::Key << "center" << YAML::Value;
        put(out, o.pose.translation_m);
        if (o.type == ObstacleType::kSphere) {
          out << YAML::Key << "radius" << YAML::Value << o.radius_m;
        } else {
          out << YAML::Key << "half_extents" << YAML::Value;
          put(out, o.half_extents_m);
          if (!o.pose.rotation.isIdentity(0.0)) {
            // ZYX Euler, the inverse of the parser's composition.
            const Eigen::Vector3d ypr = o.pose.rotation.eulerAngles(2, 1, 0) * (180.0 / M_PI);
            out << YAML::Key << "rpy_deg" << YAML::Value;
            put(out, Eigen::Vector3d(ypr(2), ypr(1), ypr(0)));
          }
        }
      }
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }

  const ConstraintSpec& c = s.constraints;
  out << YAML::Key << "constraints" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "aggregation" << YAML::Value << aggregation_name(c.aggregation);
  out << YAML::Key << "sample_stride" << YAML::Value << c.sample_stride;
  // A limit block: `false` when off, else a mapping of the overrides given.
  auto limit_block = [&](const char* key, bool enabled,
                         std::initializer_list<std::pair<const char*, const Eigen::VectorXd*>> overrides) {
    out << YAML::Key << key << YAML::Value;
    if (!enabled) {
      out << false;
      return;
    }
    out << YAML::BeginMap;
    for (const auto& [name, values] : overrides) {
      if (values->size() == 0) continue;
      out << YAML::Key << name << YAML::Value;
      put(out, *values);
    }
    out << YAML::EndMap;
  };
  limit_block("joint_position", c.joint_position, {{"lower", &c.joint_lower}, {"upper", &c.joint_upper}});
  limit_block("joint_velocity", c.joint_velocity, {{"limits", &c.velocity_limits}});
  limit_block("torque", c.torque, {{"limits", &c.torque_limits}});
  if (!c.check_points.empty() || c.has_geometry()) {
    out << YAML::Key << "obstacle_distance" << YAML::Value << YAML::BeginMap;
    if (!c.check_points.empty()) out << YAML::Key << "check_points" << YAML::Value << YAML::Flow << c.check_points;
    if (c.all_links) out << YAML::Key << "links" << YAML::Value << "all";
    else if (!c.links.empty()) out << YAML::Key << "links" << YAML::Value << YAML::Flow << c.links;
    else if (c.check_points.empty()) out << YAML::Key << "links" << YAML::Value << "none";
    out << YAML::Key << "clearance" << YAML::Value << c.clearance_m;
    if (!std::isnan(c.link_clearance_all_m)) out << YAML::Key << "link_clearance" << YAML::Value << c.link_clearance_all_m;
    if (!c.link_clearance_m.empty()) {
      out << YAML::Key << "link_clearance" << YAML::Value << YAML::BeginMap;
      for (const auto& [name, value] : c.link_clearance_m) out << YAML::Key << name << YAML::Value << value;
      out << YAML::EndMap;
    }
    // false is stated only where the default could be on (links constrained).
    if (c.self_collision == false && c.has_links()) out << YAML::Key << "self_collision" << YAML::Value << false;
    if (c.self_collision == true) {
      out << YAML::Key << "self_collision" << YAML::Value << YAML::BeginMap;
      out << YAML::Key << "clearance" << YAML::Value << c.self_clearance_m;
      out << YAML::Key << "exclude" << YAML::Value << YAML::BeginSeq;
      for (const auto& [a, b] : c.self_exclude)
        out << YAML::Flow << YAML::BeginSeq << a << b << YAML::EndSeq;
      out << YAML::EndSeq << YAML::EndMap;
    }
    out << YAML::EndMap;
  }
  if (c.balance.enabled) {
    const BalanceSpec& b = c.balance;
    out << YAML::Key << "balance" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "cop_margin" << YAML::Value << b.cop_margin_m;
    out << YAML::Key << "friction_cone" << YAML::Value << b.friction_cone;
    out << YAML::Key << "min_normal_force" << YAML::Value << b.min_normal_force_N;
    out << YAML::Key << "com_margin" << YAML::Value << b.com_margin_m;
    if (b.min_base_height_m) out << YAML::Key << "min_base_height" << YAML::Value << *b.min_base_height_m;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;

  out << YAML::Key << "fitness" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "stride" << YAML::Value << s.fitness.stride;
  out << YAML::Key << "terms" << YAML::Value << YAML::BeginSeq;
  for (const auto& t : s.fitness.terms) {
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "type" << YAML::Value << schema::spell(schema::kFitnessTermTypes, t.type);
    if (t.type == FitnessTermType::kTracking) {
      out << YAML::Key << "tasks" << YAML::Value << YAML::Flow << t.tasks;
      out << YAML::Key << "norm" << YAML::Value << schema::spell(schema::kErrorNorms, t.norm);
    }
    out << YAML::Key << "stride" << YAML::Value << t.stride;
    out << YAML::Key << "weight" << YAML::Value << t.weight;
    out << YAML::Key << "clip" << YAML::Value;
    put_number(out, t.clip);
    out << YAML::Key << "scale" << YAML::Value << t.scale << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;

  out << YAML::Key << "episode" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "duration" << YAML::Value << s.episode.duration_s;
  out << YAML::Key << "dt" << YAML::Value << s.episode.dt_s;
  out << YAML::Key << "divergence_velocity" << YAML::Value << s.episode.divergence_velocity;
  out << YAML::Key << "stop_at_first_violation" << YAML::Value << s.episode.stop_at_first_violation;
  out << YAML::EndMap;

  out << YAML::Key << "optimizer" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "algorithm" << YAML::Value << s.optimizer.algorithm;
  out << YAML::Key << "budget" << YAML::Value << s.optimizer.budget;
  out << YAML::Key << "exploration" << YAML::Value << s.optimizer.exploration;
  out << YAML::Key << "start" << YAML::Value;
  put(out, s.optimizer.start);
  if (!s.optimizer.options.empty()) {
    out << YAML::Key << "options" << YAML::Value << YAML::BeginMap;
    for (const auto& [key, value] : s.optimizer.options.items()) {
      out << YAML::Key << key << YAML::Value;
      if (value.is_array()) {
        out << YAML::BeginSeq;
        for (const auto& row : value) {
          out << YAML::Flow << YAML::BeginSeq;
          for (const auto& x : row) put_number(out, x.get<double>());
          out << YAML::EndSeq;
        }
        out << YAML::EndSeq;
      } else if (value.is_boolean()) out << value.get<bool>();
      else if (value.is_number()) out << value.get<double>();
      else out << value.get<std::string>();
    }
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  if (s.robustness.present) {
    const RobustnessSpec& b = s.robustness;
    out << YAML::Key << "robustness" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "rollouts" << YAML::Value << b.rollouts;
    out << YAML::Key << "seed" << YAML::Value << b.seed;
    out << YAML::Key << "fitness" << YAML::Value << fitness_aggregation_name(b.fitness);
    out << YAML::Key << "level" << YAML::Value << b.level;
    out << YAML::Key << "chunk" << YAML::Value << b.chunk;
    out << YAML::Key << "mass" << YAML::Value << b.mass;
    out << YAML::Key << "com" << YAML::Value << b.com_m;
    out << YAML::Key << "damping" << YAML::Value;
    put(out, b.damping_Nms);
    out << YAML::Key << "friction" << YAML::Value;
    put(out, b.friction_Nm);
    out << YAML::Key << "friction_velocity" << YAML::Value << b.friction_velocity_radps;
    out << YAML::Key << "q0" << YAML::Value << b.q0_rad;
    out << YAML::Key << "target" << YAML::Value << b.target_m;
    out << YAML::Key << "torque_noise" << YAML::Value << b.torque_noise_Nm;
    out << YAML::Key << "delay" << YAML::Value << b.delay;
    out << YAML::Key << "obstacles" << YAML::Value << b.obstacle_m;
    out << YAML::EndMap;
  }
  out << YAML::Key << "repetitions" << YAML::Value << s.repetitions;
  out << YAML::Key << "seed" << YAML::Value << s.seed;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace safeprio::engine
