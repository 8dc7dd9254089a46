#include "result_json.hpp"

#include "safeprio/engine/batch/rollout_problem.hpp"
#include "safeprio/optimize/json_number.hpp"

#include <vector>

namespace safeprio::engine {
namespace {

using optimize::number_or_null;
using optimize::numbers_or_null;

// The unsafe counts of `u` as result.json spells them.
void put_unsafe(nlohmann::json& j, const UnsafeCounts& u) {
  j["unsafe_evaluations"] = u.unsafe;
  j["unsafe_fraction"] = number_or_null(u.fraction());
  j["unsafe_violation"] = number_or_null(u.violation);
  j["rollouts"] = u.rollouts;
  j["unsafe_rollouts"] = u.unsafe_rollouts;
}

nlohmann::json model_json(const ScenarioModel& model) {
  const Scenario& s = model.scenario();
  nlohmann::json joints = nlohmann::json::array();
  const auto names = model.robot().joint_names();
  for (int j = 0; j < model.dof(); ++j)
    joints.push_back({{"name", names[static_cast<std::size_t>(j)]},
                      {"lower", number_or_null(model.joint_lower()(j))},
                      {"upper", number_or_null(model.joint_upper()(j))},
                      {"velocity", number_or_null(model.velocity_limits()(j))},
                      {"effort", number_or_null(model.torque_limits()(j))}});
  nlohmann::json tasks = nlohmann::json::array();
  for (const auto& t : s.tasks) tasks.push_back(t.name);
  nlohmann::json obstacles = nlohmann::json::array();
  for (const auto& o : s.obstacles) {
    nlohmann::json item = {{"name", o.name}};
    switch (o.type) {
      case ObstacleType::kBox:
        item["type"] = "box";
        item["half_extents"] = numbers_or_null(o.half_extents_m);
        break;
      case ObstacleType::kSphere:
        item["type"] = "sphere";
        item["radius"] = o.radius_m;
        break;
      case ObstacleType::kPlane:
        item["type"] = "plane";
        item["normal"] = numbers_or_null(o.normal);
        item["offset"] = o.offset_m;
        break;
    }
    item["center"] = numbers_or_null(o.pose.translation_m);
    nlohmann::json rotation = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) rotation.push_back(numbers_or_null(o.pose.rotation.row(r).transpose()));
    item["rotation"] = rotation;
    obstacles.push_back(item);
  }
  return {{"joints", joints},
          {"tasks", tasks},
          {"checkpoints", model.check_point_labels()},
          {"obstacles", obstacles},
          {"clearance_m", s.constraints.clearance_m}};
}

}  // namespace

nlohmann::json result_json(const ScenarioModel& model, const ExperimentResult& out, const std::string& version,
                           const ExecutionFigures& execution) {
  const Scenario& s = model.scenario();
  nlohmann::json rep_json = nlohmann::json::array();
  for (const auto& r : out.repetitions) {
    rep_json.push_back({{"rep", r.rep},
                        {"seed", r.seed},
                        {"best_fitness", number_or_null(r.best_fitness)},
                        {"violations", r.violations},
                        {"evaluations", r.optimizer.evaluations},
                        {"objective_evaluations", r.optimizer.objective_evaluations},
                        {"iterations", r.optimizer.iterations},
                        {"stop_reasons", r.optimizer.stop_reasons},
                        {"best_params", numbers_or_null(r.optimizer.x_best)}});
    put_unsafe(rep_json.back(), r.unsafe);
  }
  std::vector<double> constraints;
  for (double g : out.best.constraints) constraints.push_back(g);
  nlohmann::json out_json = {{"scenario", s.name},
          {"scenario_file", s.source_file},
          {"algo", s.optimizer.algorithm},
          {"seed", s.seed},
          {"version", version},
          {"budget", s.optimizer.budget},
          {"exploration", s.optimizer.exploration},
          {"aggregation", aggregation_name(s.constraints.aggregation)},
          {"start_params", numbers_or_null(out.start_params)},
          {"start_fitness", number_or_null(out.start.fitness)},
          {"start_violations", out.start.violated_count()},
          {"best_params", numbers_or_null(out.best_params)},
          {"best_fitness", number_or_null(out.best.fitness)},
          {"best_status", out.best.status},
          {"constraints", constraints},
          {"constraint_names", model.constraint_names()},
          {"n_constraints", model.constraint_count()},
          {"violations", out.best.violated_count()},
          {"evaluations", out.evaluations},
          {"objective_evaluations", out.objective_evaluations},
          {"simulated_steps", out.simulated_steps},
          {"repetitions", rep_json},
          {"model", model_json(model)},
          {"wall_s", out.wall_s},
          {"execution",
           {{"threads", execution.threads},
            {"remote_slots", execution.remote_slots},
            {"resumes", execution.resumes}}}};
  put_unsafe(out_json, out.unsafe);
  if (s.robustness.present) {
    // best_fitness above is the nominal rollout's; the optimizer ranked by the aggregate.
    const auto& best = out.repetitions[static_cast<std::size_t>(out.best_rep)].optimizer;
    out_json["robustness"] = {{"rollouts", s.robustness.rollouts},
                              {"seed", s.robustness.seed},
                              {"fitness", fitness_aggregation_name(s.robustness.fitness)},
                              {"level", s.robustness.level},
                              {"best_aggregate_fitness", number_or_null(fitness_from_objective(best.f_best))}};
    // The best's K rollouts as robust_rollouts.csv records them (K > 1).
    nlohmann::json per_rollout = nlohmann::json::array();
    for (std::size_t k = 0; k < out.best_rollouts.size(); ++k) {
      const RolloutResult& r = out.best_rollouts[k];
      per_rollout.push_back({{"rollout", k},
                             {"fitness", number_or_null(r.fitness)},
                             {"violations", r.violated_count()},
                             {"status", r.status}});
    }
    if (!per_rollout.empty()) out_json["robustness"]["best_rollouts"] = per_rollout;
  }
  return out_json;
}

}  // namespace safeprio::engine
