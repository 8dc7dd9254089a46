#include "safeprio/reports/run_data.hpp"

#include "data/json_fields.hpp"

#include <Eigen/Geometry>
#include <yaml-cpp/yaml.h>

namespace safeprio::reports {
namespace {

namespace jf = json_fields;

Eigen::Vector3d vec3(const nlohmann::json& obj, const char* key, const std::string& where) {
  const auto it = obj.find(key);
  if (it == obj.end()) return Eigen::Vector3d::Zero();
  if (!it->is_array() || it->size() != 3) throw InputError(where + ": '" + key + "': expected [x, y, z]");
  return {jf::as_double((*it)[0], where), jf::as_double((*it)[1], where), jf::as_double((*it)[2], where)};
}

// Accepts a 3×3 matrix (nested or flat, row-major), a quaternion [w, x, y, z]
// or roll-pitch-yaw [r, p, y] in rad (fixed axes x, y, z).
Eigen::Matrix3d rotation(const nlohmann::json& obj, const std::string& where) {
  const auto it = obj.find("rotation");
  if (it == obj.end() || it->is_null()) return Eigen::Matrix3d::Identity();
  const std::string w = where + ": 'rotation'";
  if (!it->is_array()) throw InputError(w + ": expected a 3×3 matrix, a quaternion [w,x,y,z] or rpy [r,p,y]");
  std::vector<double> flat;
  for (const auto& row : *it) {
    if (row.is_array()) {
      for (const auto& v : row) flat.push_back(jf::as_double(v, w));
    } else {
      flat.push_back(jf::as_double(row, w));
    }
  }
  if (flat.size() == 9) {
    Eigen::Matrix3d m;
    m << flat[0], flat[1], flat[2], flat[3], flat[4], flat[5], flat[6], flat[7], flat[8];
    return m;
  }
  if (flat.size() == 4) return Eigen::Quaterniond(flat[0], flat[1], flat[2], flat[3]).normalized().toRotationMatrix();
  if (flat.size() == 3) {
    return (Eigen::AngleAxisd(flat[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(flat[1], Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(flat[0], Eigen::Vector3d::UnitX()))
        .toRotationMatrix();
  }
  throw InputError(w + ": expected 9, 4 or 3 numbers, got " + std::to_string(flat.size()));
}

std::vector<std::string> names(const nlohmann::json& obj, const char* key, const std::string& where) {
  std::vector<std::string> out;
  const auto it = obj.find(key);
  if (it == obj.end()) return out;
  if (!it->is_array()) throw InputError(where + ": '" + key + "': expected an array of names");
  for (const auto& v : *it) {
    if (v.is_string()) out.push_back(v.get<std::string>());
    else if (v.is_object() && v.contains("name")) out.push_back(jf::string(v, "name", where));
    else throw InputError(where + ": '" + key + "': expected names, got " + v.dump());
  }
  return out;
}

// robot.base's type, `contacts`, `constraints.balance` and episode.duration
// (docs/SCENARIOS.md "Standing"): what the balance figure and the ground of
// the filmstrip need.
void parse_standing(const YAML::Node& root, const std::string& source, ScenarioInfo& info) {
  std::string where = "robot.base";
  try {
    if (const auto robot = root["robot"]; robot && robot.IsMap()) {
      if (const auto base = robot["base"]; base && base.IsScalar()) {
        info.floating_base = base.as<std::string>() == "floating";
      } else if (base && base.IsMap() && base["type"]) {
        info.floating_base = base["type"].as<std::string>() == "floating";
      }
    }
    where = "episode.duration";
    if (const auto episode = root["episode"]; episode && episode.IsMap() && episode["duration"])
      info.duration_s = episode["duration"].as<double>();
    where = "contacts";
    if (const auto contacts = root["contacts"]; contacts && contacts.IsMap()) {
      ContactsInfo c;
      if (contacts["friction"]) c.friction = contacts["friction"].as<double>();
      if (contacts["ground_height"]) c.ground_height_m = contacts["ground_height"].as<double>();
      if (const auto feet = contacts["feet"]; feet && feet.IsSequence()) {
        for (std::size_t i = 0; i < feet.size(); ++i) {
          where = "contacts.feet[" + std::to_string(i) + "]";
          FootInfo foot;
          foot.frame = feet[i]["frame"].as<std::string>();
          const auto size = feet[i]["size"];
          if (!size || !size.IsSequence() || size.size() != 3) throw YAML::Exception(YAML::Mark(), "size: expected [x, y, z]");
          foot.size_m = {size[0].as<double>(), size[1].as<double>(), size[2].as<double>()};
          c.feet.push_back(foot);
        }
      }
      info.contacts = c;
    }
    where = "constraints.balance";
    if (const auto constraints = root["constraints"]; constraints && constraints.IsMap()) {
      if (const auto balance = constraints["balance"]; balance && balance.IsScalar()) {
        if (balance.as<bool>()) info.balance = BalanceLimits{};  // `balance: true`: every default
      } else if (balance && balance.IsMap()) {
        BalanceLimits b;
        auto number = [&](const char* key, std::optional<double>& out) {
          if (balance[key] && !balance[key].IsNull()) out = balance[key].as<double>();
        };
        number("cop_margin", b.cop_margin_m);
        number("min_normal_force", b.min_normal_force_N);
        number("com_margin", b.com_margin_m);
        number("min_base_height", b.min_base_height_m);
        if (balance["friction_cone"]) b.friction_cone = balance["friction_cone"].as<bool>();
        info.balance = b;
      }
    }
  } catch (const YAML::Exception& e) {
    throw InputError(source + ": " + where + ": unexpected value (" + e.what() + ")");
  }
}

}  // namespace

RunResult parse_run_result(const std::string& json_text, const std::string& source) {
  const nlohmann::json j = jf::parse(json_text, source);
  if (!j.is_object()) throw InputError(source + ": expected a JSON object");
  RunResult r;
  r.scenario = jf::string(j, "scenario", source, "(unnamed scenario)");
  r.algo = jf::string(j, "algo", source, "(unknown algorithm)");
  r.version = jf::string(j, "version", source);
  r.seed = jf::unsigned_integer(j, "seed", source);
  r.start_fitness = jf::number(j, "start_fitness", source);
  r.best_fitness = jf::number(j, "best_fitness", source);
  if (j.contains("best_status")) r.best_status = jf::string(j, "best_status", source);
  if (j.contains("constraints") && j["constraints"].is_array()) {
    for (const auto& v : j["constraints"]) r.constraints.push_back(jf::as_double(v, source + ": 'constraints'"));
  }
  r.constraint_names = names(j, "constraint_names", source);
  r.violations = jf::integer(j, "violations", source);
  r.evaluations = jf::integer(j, "evaluations", source);
  r.objective_evaluations = jf::integer(j, "objective_evaluations", source);
  r.wall_s = jf::number(j, "wall_s", source);
  r.unsafe_evaluations = jf::integer(j, "unsafe_evaluations", source, -1);
  r.unsafe_fraction = jf::number(j, "unsafe_fraction", source);
  r.unsafe_violation = jf::number(j, "unsafe_violation", source);
  r.rollouts = jf::integer(j, "rollouts", source, -1);
  r.unsafe_rollouts = jf::integer(j, "unsafe_rollouts", source, -1);
  if (const auto it = j.find("repetitions"); it != j.end() && it->is_array()) {
    jf::for_each_object(*it, source + ": repetitions",
                        [&](const nlohmann::json& e, const std::string& w, std::size_t i) {
      Repetition rep;
      rep.rep = static_cast<int>(jf::integer(e, "rep", w, static_cast<long>(i)));
      rep.seed = jf::unsigned_integer(e, "seed", w);
      rep.best_fitness = jf::number(e, "best_fitness", w);
      rep.violations = jf::integer(e, "violations", w);
      rep.evaluations = jf::integer(e, "evaluations", w);
      rep.unsafe_evaluations = jf::integer(e, "unsafe_evaluations", w, -1);
      r.repetitions.push_back(rep);
    });
  }
  if (const auto it = j.find("robustness"); it != j.end() && it->is_object()) {
    const std::string w = source + ": robustness";
    r.robust_rollouts = static_cast<int>(jf::integer(*it, "rollouts", w, 1));
    r.robust_fitness = jf::string(*it, "fitness", w);
    r.robust_aggregate_fitness = jf::number(*it, "best_aggregate_fitness", w);
    if (const auto bt = it->find("best_rollouts"); bt != it->end()) {
      if (!bt->is_array()) throw InputError(w + ": 'best_rollouts': expected an array");
      jf::for_each_object(*bt, w + ".best_rollouts",
                          [&](const nlohmann::json& e, const std::string& wb, std::size_t i) {
        RobustRollout b;
        b.rollout = static_cast<int>(jf::integer(e, "rollout", wb, static_cast<long>(i)));
        b.fitness = jf::number(e, "fitness", wb);
        b.violations = jf::integer(e, "violations", wb);
        b.status = jf::string(e, "status", wb);
        r.best_rollouts.push_back(b);
      });
    }
  }
  if (const auto it = j.find("model"); it != j.end() && it->is_object()) {
    const auto& model = *it;
    const std::string w = source + ": model";
    if (const auto jt = model.find("joints"); jt != model.end() && jt->is_array()) {
      jf::for_each_object(*jt, w + ".joints", [&](const nlohmann::json& e, const std::string& wj, std::size_t i) {
        JointInfo joint;
        joint.name = jf::string(e, "name", wj, "joint" + std::to_string(i));
        joint.lower_rad = jf::number(e, "lower", wj);
        joint.upper_rad = jf::number(e, "upper", wj);
        joint.velocity_rad_s = jf::number(e, "velocity", wj, 0.0);
        joint.effort_Nm = jf::number(e, "effort", wj, 0.0);
        r.joints.push_back(joint);
      });
    }
    r.tasks = names(model, "tasks", w);
    r.checkpoints = names(model, "checkpoints", w);
    if (const auto ot = model.find("obstacles"); ot != model.end() && ot->is_array()) {
      jf::for_each_object(*ot, w + ".obstacles", [&](const nlohmann::json& e, const std::string& wo, std::size_t i) {
        ObstacleInfo o;
        o.name = jf::string(e, "name", wo, "obstacle" + std::to_string(i));
        o.type = jf::string(e, "type", wo, "box");
        o.center_m = vec3(e, "center", wo);
        o.half_extents_m = vec3(e, "half_extents", wo);
        o.radius_m = jf::number(e, "radius", wo, 0.0);
        o.rotation = rotation(e, wo);
        r.obstacles.push_back(o);
      });
    }
    r.clearance_m = jf::number(model, "clearance_m", w, 0.0);
  }
  return r;
}

ScenarioInfo parse_scenario_info(const std::string& yaml_text, const std::string& source,
                                 const std::filesystem::path& run_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError(source + ": not valid YAML (" + e.what() + ")");
  }
  ScenarioInfo info;
  if (!root.IsMap()) return info;
  try {
    if (root["name"]) info.name = root["name"].as<std::string>();
    if (const auto robot = root["robot"]; robot && robot.IsMap() && robot["urdf"]) {
      std::filesystem::path urdf = robot["urdf"].as<std::string>();
      info.urdf = urdf.is_absolute() ? urdf : run_dir / urdf;
    }
    if (const auto tasks = root["tasks"]; tasks && tasks.IsSequence()) {
      for (std::size_t i = 0; i < tasks.size(); ++i) {
        const auto task = tasks[i];
        const auto target = task["target"];
        // Only Cartesian position targets are points of a frame; posture targets are
        // joint vectors, orientation targets angles.
        if (!target || !target.IsSequence() || target.size() != 3 || !task["frame"]) continue;
        if (task["type"] && task["type"].as<std::string>() != "cartesian_position") continue;
        TaskTarget t;
        t.task = task["name"] ? task["name"].as<std::string>() : "task" + std::to_string(i);
        t.frame = task["frame"].as<std::string>();
        t.position_m = {target[0].as<double>(), target[1].as<double>(), target[2].as<double>()};
        info.targets.push_back(t);
      }
    }
  } catch (const YAML::Exception& e) {
    throw InputError(source + ": unexpected value (" + e.what() + "); expected robot.urdf: path and "
                     "tasks[].target: [x, y, z]");
  }
  parse_standing(root, source, info);
  return info;
}

RunData load_run(const std::filesystem::path& dir) {
  RunData d;
  d.dir = dir;
  try {
    const auto path = dir / "result.json";
    d.result = parse_run_result(jf::read_text(path), path.string());
  } catch (const std::exception& e) {
    d.result_error = e.what();
  }
  auto table = [&](const char* name, std::optional<CsvTable>& out, std::string& error) {
    try {
      out = CsvTable::read(dir / name);
      if (out->rows() == 0) {
        error = (dir / name).string() + ": header only, no data rows";
        out.reset();
      }
    } catch (const std::exception& e) {
      error = e.what();
    }
  };
  try {
    const auto path = dir / "config.yaml";
    d.scenario = parse_scenario_info(jf::read_text(path), path.string(), dir);
  } catch (const std::exception& e) {
    d.scenario_error = e.what();
  }
  table("log.csv", d.log, d.log_error);
  table("best_rollout.csv", d.rollout, d.rollout_error);
  std::error_code ec;
  if (std::filesystem::exists(dir / "audit.json", ec)) {
    const auto path = (dir / "audit.json").string();
    try {
      const nlohmann::json j = jf::parse(jf::read_text(dir / "audit.json"), path);
      const auto& audits = j.at("audits");
      if (!audits.is_array() || audits.empty()) throw InputError(path + ": audits: expected a non-empty list");
      const auto& best = audits.front();
      GeometryAuditInfo info;
      info.touches = best.at("touches").get<bool>();
      info.summary = best.at("summary").get<std::string>();
      info.violated = best.at("violated_constraints").get<int>();
      info.not_checked = best.at("not_checked").get<std::vector<std::string>>();
      for (const auto& pair : best.at("obstacles")) {
        const auto& distance = pair.at("distance_m");
        if (distance.is_number() && !(distance.get<double>() >= info.closest_m)) info.closest_m = distance.get<double>();
      }
      d.audit = info;
    } catch (const InputError& e) {
      d.audit_error = e.what();
    } catch (const std::exception& e) {
      d.audit_error = path + ": " + e.what();
    }
  }
  if (std::filesystem::exists(dir / "robust_rollouts.csv", ec)) {
    table("robust_rollouts.csv", d.robust, d.robust_error);
    if (d.robust && !d.robust->has("rollout")) {
      d.robust_error = d.robust->source() + ": no 'rollout' column";
      d.robust.reset();
    }
  }
  return d;
}

}  // namespace safeprio::reports
