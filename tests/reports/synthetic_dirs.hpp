// Synthetic run and benchmark directories written from docs/FORMATS.md, so
// the report can be tested before (and independently of) real outputs.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

namespace safeprio::reports::testing {

// Small deterministic generator: tests must not depend on the library's RNG.
struct Lcg {
  std::uint64_t s;
  double uniform() {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(s >> 11) / 9007199254740992.0;
  }
  double normal() {
    const double u = std::max(uniform(), 1e-300), v = uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * std::numbers::pi * v);
  }
};

inline void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << text;
}

inline std::string num(double v) {
  if (std::isnan(v)) return "nan";
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

struct SyntheticRun {
  int reps = 3;
  int iterations = 40;
  int params = 6;
  int samples = 201;  ///< rows of best_rollout.csv
  double duration_s = 2.0;
  double clearance_m = 0.05;
};

inline const std::vector<std::string>& joint_names() {
  static const std::vector<std::string> names{"a1", "a2", "a3", "a4", "a5", "a6", "a7"};
  return names;
}

inline nlohmann::json run_result_json(const SyntheticRun& cfg) {
  using nlohmann::json;
  const double deg = std::numbers::pi / 180.0;
  const double lim[7] = {170, 120, 170, 120, 170, 120, 170};
  const double vel[7] = {1.92, 1.92, 2.23, 2.23, 3.56, 3.21, 3.21};
  const double eff[7] = {176, 176, 100, 100, 100, 38, 38};
  json joints = json::array();
  for (int i = 0; i < 7; ++i) {
    joints.push_back({{"name", joint_names()[static_cast<std::size_t>(i)]},
                      {"lower", -lim[i] * deg},
                      {"upper", lim[i] * deg},
                      {"velocity", vel[i]},
                      {"effort", eff[i]}});
  }
  json reps = json::array();
  for (int r = 0; r < cfg.reps; ++r) {
    reps.push_back({{"rep", r}, {"seed", 100 + r}, {"best_fitness", -0.5 + 0.1 * r}, {"violations", r == 2 ? 1 : 0},
                    {"evaluations", cfg.iterations * 10}, {"best_params", json::array({0.1, 0.2})}});
  }
  return {{"scenario", "synthetic_reach"}, {"algo", "cmaes-adaptive"}, {"seed", 7}, {"version", "0.1.0"},
          {"start_params", json::array({0, 0})}, {"start_fitness", -2.5}, {"best_params", json::array({0.1, 0.2})},
          {"best_fitness", -0.4}, {"constraints", json::array({-0.1, -0.02})},
          {"constraint_names", json::array({"joint_limits", "obstacle_distance"})}, {"n_constraints", 2},
          {"violations", 0}, {"evaluations", cfg.reps * cfg.iterations * 10}, {"objective_evaluations", 1200},
          {"wall_s", 12.5}, {"repetitions", reps},
          {"model",
           {{"joints", joints},
            {"tasks", json::array({"ee_position", "posture"})},
            {"checkpoints", json::array({"elbow", "wrist"})},
            {"obstacles", json::array({{{"name", "table"}, {"type", "box"}, {"center", {0.55, 0.0, 0.2}},
                                        {"half_extents", {0.15, 0.25, 0.2}}, {"rotation", {1, 0, 0, 0}}},
                                       {{"name", "ball"}, {"type", "sphere"}, {"center", {0.3, 0.35, 0.6}},
                                        {"radius", 0.08}}})},
            {"clearance_m", cfg.clearance_m}}}};
}

inline std::string log_csv(const SyntheticRun& cfg) {
  std::ostringstream s;
  s << "rep,iteration,evaluations,objective_evaluations,sigma,axis_ratio,fitness,best_fitness,best_feasible_fitness,"
       "violation,n_violated,unsafe_evaluations,unsafe_fraction,unsafe_violation,rollouts,unsafe_rollouts";
  for (int i = 0; i < cfg.params; ++i) s << ",mean_" << i;
  for (int i = 0; i < cfg.params; ++i) s << ",std_" << i;
  s << "\n";
  Lcg rng{42};
  for (int r = 0; r < cfg.reps; ++r) {
    double best = -1e300, best_feasible = std::nan("");
    long unsafe = 0;
    double unsafe_violation = 0.0;
    for (int it = 0; it < cfg.iterations; ++it) {
      const double sigma = 0.3 * std::exp(-0.05 * it) * (1 + 0.1 * r);
      const double fit = -3.0 + 2.5 * (1 - std::exp(-0.1 * it)) + 0.1 * rng.normal() + 0.05 * r;
      const double viol = it < 5 ? std::max(0.0, 0.5 - 0.1 * it + 0.05 * rng.normal()) : 0.0;
      best = std::max(best, fit);
      if (viol == 0.0) best_feasible = std::isnan(best_feasible) ? fit : std::max(best_feasible, fit);
      s << r << "," << it << "," << (it + 1) * 10 << "," << (it + 1) * 10 << "," << num(sigma) << ","
        << num(1.0 + 0.3 * it) << "," << num(fit) << "," << num(best) << "," << num(best_feasible) << ","
        << num(viol) << "," << (viol > 0 ? 1 : 0);
      // Ten rollouts per row; the row's best violating counts one unsafe.
      unsafe += viol > 0 ? 1 : 0;
      unsafe_violation += viol;
      s << "," << unsafe << "," << num(static_cast<double>(unsafe) / ((it + 1) * 10)) << "," << num(unsafe_violation)
        << "," << (it + 1) * 10 << "," << unsafe;
      for (int i = 0; i < cfg.params; ++i) s << "," << num(0.5 + 0.3 * std::sin(0.1 * it + i) + 0.01 * r);
      for (int i = 0; i < cfg.params; ++i) s << "," << num(sigma * (1.0 + 0.2 * i));
      s << "\n";
    }
  }
  return s.str();
}

inline std::string rollout_csv(const SyntheticRun& cfg) {
  std::ostringstream s;
  const auto& joints = joint_names();
  s << "t";
  for (const auto& j : joints) s << ",q_" << j;
  for (const auto& j : joints) s << ",qd_" << j;
  for (const auto& j : joints) s << ",u_" << j;
  s << ",alpha_ee_position,alpha_posture,err_ee_position,err_posture";
  for (const char* cp : {"elbow", "wrist"}) {
    for (const char* ob : {"table", "ball"}) s << ",dist_" << cp << "__" << ob;
  }
  for (const char* f : {"ee", "elbow", "wrist"}) s << ",pos_" << f << "_x,pos_" << f << "_y,pos_" << f << "_z";
  s << "\n";
  const double eff[7] = {176, 176, 100, 100, 100, 38, 38};
  for (int k = 0; k < cfg.samples; ++k) {
    const double t = cfg.duration_s * k / (cfg.samples - 1.0);
    s << num(t);
    for (int i = 0; i < 7; ++i) s << "," << num(0.8 * std::sin(1.5 * t + i));
    for (int i = 0; i < 7; ++i) s << "," << num(1.2 * std::cos(1.5 * t + i));
    for (int i = 0; i < 7; ++i) s << "," << num(0.7 * eff[i] * std::sin(2.0 * t + 0.5 * i));
    const double a = 1.0 / (1.0 + std::exp(-4.0 * (t - 1.0)));
    s << "," << num(a) << "," << num(1.0 - 0.8 * a) << "," << num(0.3 * std::exp(-2.0 * t)) << ","
      << num(0.1 + 0.05 * std::sin(t));
    for (int c = 0; c < 2; ++c) {
      for (int o = 0; o < 2; ++o) s << "," << num(cfg.clearance_m + 0.02 + 0.1 * (1 + c + o) * std::pow(t - 1.0, 2));
    }
    const double ex = 0.3 + 0.2 * t, ey = -0.2 + 0.25 * t, ez = 0.8 - 0.1 * t;
    s << "," << num(ex) << "," << num(ey) << "," << num(ez);
    s << "," << num(0.1 + 0.05 * t) << "," << num(-0.05 + 0.08 * t) << "," << num(0.6);
    s << "," << num(0.2 + 0.15 * t) << "," << num(-0.1 + 0.2 * t) << "," << num(0.75 - 0.05 * t);
    s << "\n";
  }
  return s.str();
}

inline void write_run_dir(const std::filesystem::path& dir, const SyntheticRun& cfg = {}) {
  std::filesystem::create_directories(dir);
  write_file(dir / "config.yaml",
             "name: synthetic_reach\n"
             "tasks:\n"
             "  - name: ee_position\n    type: cartesian_position\n    frame: ee\n    target: [0.7, 0.3, 0.6]\n"
             "  - name: posture\n    type: posture\n    target: [0, 0, 0, 0, 0, 0, 0]\n");
  write_file(dir / "result.json", run_result_json(cfg).dump(2));
  write_file(dir / "log.csv", log_csv(cfg));
  write_file(dir / "best_rollout.csv", rollout_csv(cfg));
}

struct SyntheticBench {
  std::vector<std::string> problems{"g06", "TR2"};
  std::vector<std::string> algos{"cmaes-vanilla", "cmaes11-constrained", "slsqp"};
  int reps = 7;
  int budget = 1500;
};

inline nlohmann::json bench_results_json(const SyntheticBench& cfg) {
  using nlohmann::json;
  json runs = json::array();
  Lcg rng{7};
  for (const auto& p : cfg.problems) {
    const double f_star = p == "g06" ? -6961.81388 : 2.0;
    for (std::size_t a = 0; a < cfg.algos.size(); ++a) {
      for (int r = 0; r < cfg.reps; ++r) {
        const double rate = 0.004 * (1.0 + a) * (1.0 + 0.2 * rng.uniform());
        json trace = json::array();
        double gap = 0.0;
        for (int e = 10; e <= cfg.budget; e += 10) {
          gap = 100.0 * std::exp(-rate * e) + 1e-10;
          trace.push_back({e, e < 30 ? std::nan("") : f_star + gap, 0.0});
        }
        const double m1 = gap * (1.0 + rng.uniform());
        runs.push_back({{"problem", p}, {"algo", cfg.algos[a]}, {"rep", r}, {"seed", 1000 + r}, {"m1", m1},
                        {"m2", a == 2 && r == 0 ? 1e-3 : 0.0}, {"m3", 300 + 100 * a + 10 * r + 50 * rng.uniform()},
                        {"m4", f_star + gap}, {"f_best", f_star + gap}, {"f_star", f_star},
                        {"x_best", json::array({1.0, 1.0})}, {"objective_evaluations", cfg.budget},
                        {"constraint_evaluations", cfg.budget}, {"evaluations", cfg.budget}, {"iterations", cfg.budget / 10},
                        {"feasible", true}, {"success", gap < 1e-6}, {"stop_reason", "budget"}, {"wall_s", 0.01},
                        {"trace", trace}});
      }
    }
  }
  return {{"version", "0.1.0"}, {"command", "safeprio bench analytic --out synthetic"}, {"problems", cfg.problems},
          {"algos", cfg.algos}, {"reps", cfg.reps}, {"budget", cfg.budget}, {"exploration", 0.1}, {"seed", 1},
          {"success_tolerance", 1e-6}, {"feasibility_tolerance", 1e-8}, {"runs", runs}};
}

inline void write_bench_dir(const std::filesystem::path& dir, const SyntheticBench& cfg = {}) {
  std::filesystem::create_directories(dir);
  write_file(dir / "results.json", bench_results_json(cfg).dump());
  write_file(dir / "summary.csv", "problem,algo,n,success_rate\n");
}

}  // namespace safeprio::reports::testing
