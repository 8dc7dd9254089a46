#include "safeprio/engine/scenario/schema.hpp"

#include <map>
#include <stdexcept>

namespace safeprio::engine::schema {

const std::vector<Section>& sections() {
  static const std::vector<Section> table = {
      {"", {"name", "robot", "initial_state", "tasks", "priorities", "obstacles", "contacts", "disturbances", "constraints",
            "fitness", "episode", "optimizer", "robustness", "repetitions", "seed"}, {}},
      {"robot", {"urdf", "packages", "actuated_joints", "locked_joints", "points", "inertia", "world_frame", "base"}, {}},
      {"robot.base", {"type", "xyz", "quaternion_xyzw", "rpy_deg"}, {"rpy_deg"}},
      {"robot.points[]", {"name", "link", "offset"}, {}},
      {"initial_state", {"q", "q_deg", "qd", "qd_deg"}, {"q_deg", "qd_deg"}},
      {"tasks[]", {"name", "type", "frame", "target", "target_deg", "kp", "kd", "lambda", "metric", "pinv_tolerance"},
       {"target_deg"}},
      {"priorities", {"rbf_per_task", "width", "lower", "upper"}, {}},
      {"obstacles[]", {"name", "type", "center", "half_extents", "radius", "rpy_deg", "normal", "offset"}, {}},
      {"contacts", {"friction", "ground_height", "feet"}, {}},
      {"contacts.feet[]", {"frame", "size"}, {}},
      {"disturbances[]", {"link", "force", "point", "start", "duration"}, {}},
      {"constraints", {"aggregation", "sample_stride", "joint_position", "joint_velocity", "torque", "obstacle_distance",
                       "balance"}, {}},
      {"constraints.joint_position", {"lower", "lower_deg", "upper", "upper_deg"}, {"lower_deg", "upper_deg"}},
      {"constraints.joint_velocity", {"limits", "limits_deg"}, {"limits_deg"}},
      {"constraints.torque", {"limits"}, {}},
      {"constraints.obstacle_distance", {"check_points", "links", "clearance", "link_clearance", "self_collision"}, {}},
      {"constraints.obstacle_distance.self_collision", {"clearance", "exclude"}, {}},
      {"constraints.balance", {"cop_margin", "friction_cone", "min_normal_force", "com_margin", "min_base_height"}, {}},
      {"fitness", {"stride", "terms"}, {}},
      {"fitness.terms[]", {"type", "task", "tasks", "norm", "stride", "weight", "clip", "scale"}, {"task"}},
      {"episode", {"duration", "dt", "divergence_velocity", "stop_at_first_violation"}, {}},
      {"optimizer", {"algorithm", "budget", "exploration", "start", "options"}, {}},
      {"robustness", {"rollouts", "seed", "fitness", "level", "chunk", "mass", "com", "damping", "friction",
                      "friction_velocity", "q0", "q0_deg", "target", "torque_noise", "delay", "obstacles"}, {"q0_deg"}},
  };
  return table;
}

const std::vector<std::string>& keys_of(const std::string& path) {
  static const std::map<std::string, std::vector<std::string>> all = [] {
    std::map<std::string, std::vector<std::string>> out;
    for (const Section& s : sections()) out[s.path] = s.keys;
    return out;
  }();
  const auto it = all.find(path);
  if (it == all.end()) throw std::out_of_range("scenario schema has no mapping '" + path + "'");
  return it->second;
}

}  // namespace safeprio::engine::schema
