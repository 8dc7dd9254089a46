#include "safeprio/reports/bench_data.hpp"

#include "data/json_fields.hpp"

#include <algorithm>

namespace safeprio::reports {
namespace {
namespace jf = json_fields;

std::vector<std::string> string_list(const nlohmann::json& j, const char* key, const std::string& where) {
  std::vector<std::string> out;
  if (const auto it = j.find(key); it != j.end() && it->is_array()) {
    for (const auto& v : *it) {
      if (!v.is_string()) throw InputError(where + ": '" + key + "': expected strings, got " + v.dump());
      out.push_back(v.get<std::string>());
    }
  }
  return out;
}

void add_unique(std::vector<std::string>& list, const std::string& name) {
  if (std::find(list.begin(), list.end(), name) == list.end()) list.push_back(name);
}

}  // namespace

BenchData parse_bench_results(const std::string& json_text, const std::string& source) {
  const nlohmann::json j = jf::parse(json_text, source);
  if (!j.is_object()) throw InputError(source + ": expected a JSON object");
  BenchData b;
  b.command = jf::string(j, "command", source);
  b.kind = jf::string(j, "kind", source, "analytic");
  b.problems = string_list(j, "problems", source);
  b.algos = string_list(j, "algos", source);
  b.reps = static_cast<int>(jf::integer(j, "reps", source));
  b.budget = jf::integer(j, "budget", source);
  b.feasibility_tolerance = jf::number(j, "feasibility_tolerance", source);
  b.success_tolerance = jf::number(j, "success_tolerance", source);
  const auto& runs = jf::array(j, "runs", source);
  jf::for_each_object(runs, source + ": runs", [&](const nlohmann::json& e, const std::string& w, std::size_t) {
    BenchRun r;
    r.problem = jf::string(e, "problem", w);
    r.algo = jf::string(e, "algo", w);
    if (r.problem.empty() || r.algo.empty()) throw InputError(w + ": 'problem' and 'algo' are required");
    r.rep = static_cast<int>(jf::integer(e, "rep", w));
    r.m1 = jf::number(e, "m1", w);
    r.m2 = jf::number(e, "m2", w);
    r.m3 = jf::number(e, "m3", w);
    r.m4 = jf::number(e, "m4", w);
    r.f_best = jf::number(e, "f_best", w);
    r.f_star = jf::number(e, "f_star", w);
    r.evaluations = jf::integer(e, "evaluations", w);
    r.objective_evaluations = jf::integer(e, "objective_evaluations", w);
    r.constraint_evaluations = jf::integer(e, "constraint_evaluations", w);
    r.feasible = jf::boolean(e, "feasible", w);
    r.success = jf::boolean(e, "success", w);
    r.wall_s = jf::number(e, "wall_s", w);
    r.unsafe_evaluations = jf::integer(e, "unsafe_evaluations", w, -1);
    if (const auto g = e.find("geometry"); g != e.end() && !g->is_null()) {
      if (!g->is_object()) throw InputError(w + ".geometry: expected an object (the audit of the best) or null");
      r.geometry_touches = jf::boolean(*g, "touches", w + ".geometry") ? 1 : 0;
      r.geometry_summary = jf::string(*g, "summary", w + ".geometry");
    }
    if (const auto t = e.find("trace"); t != e.end() && t->is_array()) {
      for (std::size_t k = 0; k < t->size(); ++k) {
        const auto& row = (*t)[k];
        const std::string wt = w + ".trace[" + std::to_string(k) + "]";
        if (!row.is_array() || row.size() < 3) throw InputError(wt + ": expected [evaluations, best_feasible_f, violation]");
        r.trace.push_back({jf::as_double(row[0], wt), jf::as_double(row[1], wt), jf::as_double(row[2], wt),
                           row.size() > 3 ? jf::as_double(row[3], wt) : std::numeric_limits<double>::quiet_NaN()});
      }
    }
    add_unique(b.problems, r.problem);
    add_unique(b.algos, r.algo);
    b.runs.push_back(std::move(r));
  });
  return b;
}

BenchData load_bench(const std::filesystem::path& dir) {
  const auto path = dir / "results.json";
  BenchData b = parse_bench_results(jf::read_text(path), path.string());
  b.dir = dir;
  return b;
}

}  // namespace safeprio::reports
