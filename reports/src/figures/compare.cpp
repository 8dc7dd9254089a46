// `safeprio compare`: the table, the verdict and compare.md / compare.html.
#include "safeprio/reports/compare.hpp"

#include "data/markup.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace safeprio::reports {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool same_bits(double x, double y) {
  if (std::isnan(x) && std::isnan(y)) return true;
  return std::memcmp(&x, &y, sizeof x) == 0;
}

// Smallest value of f over the rows of `column` (NaN rows skipped; NaN when none).
template <class F>
double min_over(const CsvTable& t, const std::string& column, F f) {
  if (!t.has(column)) return kNaN;
  double m = kNaN;
  for (double v : t.column(column)) {
    const double g = f(v);
    if (std::isfinite(g) && !(g >= m)) m = g;
  }
  return m;
}

const JointInfo* find_joint(const RunResult& r, const std::string& name) {
  for (const auto& j : r.joints) {
    if (j.name == name) return &j;
  }
  return nullptr;
}

// Margin of `run` to the limit `name` (see Approach); NaN when not available.
double margin(const RunData& run, const std::string& name) {
  if (!run.rollout || !run.result) return kNaN;
  const CsvTable& t = *run.rollout;
  const auto joint_margin = [&](const std::string& prefix, const std::string& column_prefix) {
    const JointInfo* j = find_joint(*run.result, name.substr(prefix.size()));
    if (!j) return kNaN;
    const std::string col = column_prefix + j->name;
    if (prefix == "q_") return min_over(t, col, [j](double q) { return std::min(q - j->lower_rad, j->upper_rad - q); });
    const double limit = prefix == "qd_" ? j->velocity_rad_s : j->effort_Nm;
    if (!(limit > 0)) return kNaN;
    return min_over(t, col, [limit](double v) { return limit - std::abs(v); });
  };
  if (name.rfind("qd_", 0) == 0) return joint_margin("qd_", "qd_");
  if (name.rfind("q_", 0) == 0) return joint_margin("q_", "q_");
  if (name.rfind("tau_", 0) == 0) return joint_margin("tau_", "u_");
  if (name.rfind("dist_", 0) == 0) {
    const double clearance = run.result->clearance_m;
    return min_over(t, name, [clearance](double d) { return d - clearance; });
  }
  return kNaN;
}

// The limits of the scenario, from its constraint names: q_lower_j / q_upper_j → q_j, and so on.
std::vector<std::pair<std::string, std::string>> limits_of(const RunResult& r) {
  std::vector<std::pair<std::string, std::string>> out;
  std::set<std::string> seen;
  for (const auto& c : r.constraint_names) {
    std::string name = c, unit;
    for (const auto& [side, base, u] : std::vector<std::tuple<std::string, std::string, std::string>>{
             {"q_lower_", "q_", "rad"}, {"q_upper_", "q_", "rad"}, {"qd_lower_", "qd_", "rad/s"},
             {"qd_upper_", "qd_", "rad/s"}, {"tau_lower_", "tau_", "N·m"}, {"tau_upper_", "tau_", "N·m"}}) {
      if (c.rfind(side, 0) == 0) {
        name = base + c.substr(side.size());
        unit = u;
      }
    }
    if (c.rfind("dist_", 0) == 0) unit = "m";
    if (!unit.empty() && seen.insert(name).second) out.emplace_back(name, unit);
  }
  return out;
}

std::string signed_number(double v) { return (v > 0 ? "+" : "") + format_number(v); }

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file.string() + ": not valid JSON: " + e.what());
  }
}

struct RegressCheck {
  double fitness = kNaN;
  int violations = 0;
};

// regression.json: (baseline name, check) → fitness and violations.
std::map<std::pair<std::string, std::string>, RegressCheck> read_regression(const fs::path& file) {
  const nlohmann::json j = read_json(file);
  if (j.value("format", std::string()) != "safeprio-regression")
    throw InputError(file.string() + ": format: expected \"safeprio-regression\"");
  std::map<std::pair<std::string, std::string>, RegressCheck> out;
  if (!j.contains("baselines") || !j["baselines"].is_array()) throw InputError(file.string() + ": baselines: expected an array");
  for (const auto& b : j["baselines"]) {
    const std::string name = fs::path(b.value("file", std::string())).stem().string();
    if (!b.contains("checks") || !b["checks"].is_array()) throw InputError(file.string() + ": baselines[" + name + "].checks: expected an array");
    for (const auto& c : b["checks"]) {
      RegressCheck rc;
      rc.fitness = c.contains("fitness") && c["fitness"].is_number() ? c["fitness"].get<double>() : kNaN;
      rc.violations = c.value("violations", 0);
      out[{name, c.value("check", std::string())}] = rc;
    }
  }
  return out;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(path.string() + ": cannot open for writing");
  out << text;
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

}  // namespace

bool Comparison::worse() const {
  return std::any_of(runs.begin(), runs.end(), [](const RunComparison& r) { return r.worse; }) ||
         std::any_of(checks.begin(), checks.end(), [](const CheckComparison& c) { return c.worse; });
}

bool Comparison::identical() const {
  return std::all_of(runs.begin(), runs.end(), [](const RunComparison& r) { return r.identical; }) &&
         std::all_of(checks.begin(), checks.end(), [](const CheckComparison& c) {
           return same_bits(c.fitness_a, c.fitness_b) && c.violations_a == c.violations_b;
         });
}

RunComparison compare_runs(const RunData& a, const RunData& b, const CompareOptions& options) {
  if (!a.result) throw InputError(a.result_error.empty() ? (a.dir / "result.json").string() + ": missing" : a.result_error);
  if (!b.result) throw InputError(b.result_error.empty() ? (b.dir / "result.json").string() + ": missing" : b.result_error);
  const RunResult& ra = *a.result;
  const RunResult& rb = *b.result;
  if (ra.scenario != rb.scenario)
    throw InputError((b.dir / "result.json").string() + ": scenario: '" + rb.scenario + "', but " +
                     (a.dir / "result.json").string() + " has '" + ra.scenario + "' (compare needs runs of one scenario)");
  if (ra.constraint_names != rb.constraint_names)
    throw InputError((b.dir / "result.json").string() + ": constraint_names differ from " +
                     (a.dir / "result.json").string() + " (compare needs runs of one scenario)");
  RunComparison c;
  c.a = a.dir;
  c.b = b.dir;
  c.scenario = ra.scenario;
  c.fitness_a = ra.best_fitness;
  c.fitness_b = rb.best_fitness;
  c.violations_a = ra.violations;
  c.violations_b = rb.violations;
  c.evaluations_a = ra.evaluations;
  c.evaluations_b = rb.evaluations;
  c.unsafe_a = ra.unsafe_evaluations;
  c.unsafe_b = rb.unsafe_evaluations;
  c.unsafe_fraction_a = ra.unsafe_fraction;
  c.unsafe_fraction_b = rb.unsafe_fraction;
  auto geometry = [](const RunData& run, int& touches, double& closest, std::string& line) {
    closest = std::numeric_limits<double>::quiet_NaN();
    if (!run.audit) {
      line = run.audit_error.empty() ? "not audited" : run.audit_error;
      return;
    }
    touches = run.audit->touches ? 1 : 0;
    closest = run.audit->closest_m;
    line = run.audit->summary;
  };
  geometry(a, c.touches_a, c.closest_a, c.geometry_a);
  geometry(b, c.touches_b, c.closest_b, c.geometry_b);
  c.identical = same_bits(c.fitness_a, c.fitness_b) && c.violations_a == c.violations_b &&
                c.evaluations_a == c.evaluations_b && ra.constraints.size() == rb.constraints.size();
  for (std::size_t i = 0; i < ra.constraints.size() && i < rb.constraints.size(); ++i) {
    c.identical = c.identical && same_bits(ra.constraints[i], rb.constraints[i]);
    const std::string name = i < ra.constraint_names.size() ? ra.constraint_names[i] : "#" + std::to_string(i);
    if (rb.constraints[i] > 0.0 && !(ra.constraints[i] > 0.0)) c.newly_violated.push_back(name);
  }
  for (const auto& [name, unit] : limits_of(ra)) {
    Approach ap{name, unit, margin(a, name), margin(b, name)};
    c.identical = c.identical && same_bits(ap.a, ap.b);
    c.approaches.push_back(ap);
  }
  if (!(c.fitness_b >= c.fitness_a - options.fitness_tolerance)) {
    c.reasons.push_back("best fitness φ " + format_number(c.fitness_b) + " < " + format_number(c.fitness_a) + " − " +
                        format_number(options.fitness_tolerance) + " (A's minus the tolerance)");
  }
  if (!c.newly_violated.empty()) {
    std::string list;
    for (const auto& n : c.newly_violated) list += (list.empty() ? "" : ", ") + n;
    c.reasons.push_back("B violates " + std::to_string(c.newly_violated.size()) + " constraint(s) A does not: " + list);
  }
  if (c.touches_b == 1 && c.touches_a == 0)
    c.reasons.push_back("B's best touches an obstacle with its geometry and A's does not (" + c.geometry_b + ")");
  c.worse = !c.reasons.empty();
  return c;
}

Comparison compare_directories(const fs::path& a, const fs::path& b, const CompareOptions& options) {
  Comparison out;
  std::error_code ec;
  const bool regress_a = fs::exists(a / "regression.json", ec), regress_b = fs::exists(b / "regression.json", ec);
  if (regress_a != regress_b)
    throw InputError((regress_a ? b : a).string() + ": no regression.json, but " + (regress_a ? a : b).string() +
                     " is a regress directory (compare two of one kind)");
  if (!regress_a) {
    for (const auto& d : {a, b}) {
      if (!fs::exists(d / "result.json", ec))
        throw InputError(d.string() + ": neither a run directory (result.json) nor a regress directory (regression.json)");
    }
    out.runs.push_back(compare_runs(load_run(a), load_run(b), options));
    return out;
  }
  const auto checks_a = read_regression(a / "regression.json");
  const auto checks_b = read_regression(b / "regression.json");
  std::set<std::string> names;
  for (const auto& [key, ca] : checks_a) {
    const auto it = checks_b.find(key);
    if (it == checks_b.end()) continue;
    CheckComparison c{key.first, key.second, ca.fitness, it->second.fitness, ca.violations, it->second.violations, false};
    c.worse = !(c.fitness_b >= c.fitness_a - options.fitness_tolerance) || (c.violations_b > 0 && c.violations_a == 0);
    out.checks.push_back(c);
    names.insert(key.first);
  }
  if (out.checks.empty())
    throw InputError(b.string() + "/regression.json: no check in common with " + a.string() + "/regression.json");
  for (const auto& name : names) {
    if (fs::exists(a / name / "result.json", ec) && fs::exists(b / name / "result.json", ec)) {
      out.runs.push_back(compare_runs(load_run(a / name), load_run(b / name), options));
      out.runs.back().name = name;
    }
  }
  return out;
}

namespace {

std::string checks_markdown(const std::vector<CheckComparison>& checks) {
  std::ostringstream md;
  if (checks.empty()) return {};
  md << "| baseline | check | φ A | φ B | B − A | violations A | violations B | verdict |\n"
        "|---|---|---|---|---|---|---|---|\n";
  for (const auto& c : checks) {
    md << "| " << c.baseline << " | " << c.check << " | " << format_number(c.fitness_a) << " | "
       << format_number(c.fitness_b) << " | " << signed_number(c.fitness_b - c.fitness_a) << " | " << c.violations_a
       << " | " << c.violations_b << " | " << (c.worse ? "**B worse**" : "ok") << " |\n";
  }
  md << "\n";
  return md.str();
}

std::string run_markdown(const RunComparison& r) {
  std::ostringstream md;
  if (!r.name.empty()) md << "## " << r.name << "\n\n";
  md << "A: `" << r.a.string() << "`, B: `" << r.b.string() << "` (scenario " << r.scenario << ")\n\n"
     << "| quantity | A | B | B − A |\n|---|---|---|---|\n"
     << "| best fitness φ | " << format_number(r.fitness_a) << " | " << format_number(r.fitness_b) << " | "
     << signed_number(r.fitness_b - r.fitness_a) << " |\n"
     << "| violated constraints | " << r.violations_a << " | " << r.violations_b << " | "
     << (r.violations_b - r.violations_a > 0 ? "+" : "") << r.violations_b - r.violations_a << " |\n"
     << "| evaluations | " << r.evaluations_a << " | " << r.evaluations_b << " | "
     << (r.evaluations_b - r.evaluations_a > 0 ? "+" : "") << r.evaluations_b - r.evaluations_a << " |\n";
  auto unsafe = [](long count, double fraction) {
    return count < 0 ? std::string("not recorded")
                     : std::to_string(count) + " (" + format_number(100.0 * fraction) + " %)";
  };
  md << "| unsafe rollouts while learning | " << unsafe(r.unsafe_a, r.unsafe_fraction_a) << " | "
     << unsafe(r.unsafe_b, r.unsafe_fraction_b) << " | "
     << (r.unsafe_a < 0 || r.unsafe_b < 0 ? std::string("") : signed_number(static_cast<double>(r.unsafe_b - r.unsafe_a)))
     << " |\n";
  if (r.touches_a >= 0 || r.touches_b >= 0) {
    auto cell = [](int touches, const std::string& line) {
      return touches < 0 ? md_escape(line) : (touches ? "**touches**: " : "clear: ") + md_escape(line);
    };
    md << "| whole geometry of the best (audit.json) | " << cell(r.touches_a, r.geometry_a) << " | "
       << cell(r.touches_b, r.geometry_b) << " | "
       << (r.touches_a >= 0 && r.touches_b >= 0 ? signed_number(r.closest_b - r.closest_a) + " m closest" : "")
       << " |\n";
  }
  md << "\n";
  if (!r.approaches.empty()) {
    md << "Closest approach of the best trajectory to each limit (smallest margin over time; < 0 is beyond it):\n\n"
          "| limit | unit | A | B | B − A |\n|---|---|---|---|---|\n";
    for (const auto& ap : r.approaches) {
      md << "| " << ap.name << " | " << ap.unit << " | " << format_number(ap.a) << " | " << format_number(ap.b)
         << " | " << signed_number(ap.b - ap.a) << " |\n";
    }
    md << "\n";
  }
  if (r.identical) {
    md << "Verdict: no difference.\n\n";
  } else if (r.worse) {
    md << "Verdict: **B is worse**:";
    for (const auto& why : r.reasons) md << " " << why << ";";
    md << "\n\n";
  } else {
    md << "Verdict: B is not worse (φ " << signed_number(r.fitness_b - r.fitness_a) << ", no new violation).\n\n";
  }
  return md.str();
}

}  // namespace

std::string comparison_markdown(const Comparison& cmp) {
  std::string md = checks_markdown(cmp.checks);
  for (const auto& r : cmp.runs) md += run_markdown(r);
  return md;
}

std::vector<fs::path> write_comparison(const Comparison& cmp, const fs::path& out) {
  std::vector<fs::path> written;
  fs::create_directories(out);
  std::ostringstream md;
  md << "# Comparison: A (blue) vs B (orange, dashed)\n\n"
     << (cmp.identical() ? "No difference." : cmp.worse() ? "**B is worse than A.**" : "B is not worse than A.")
     << "\n\n"
     << checks_markdown(cmp.checks);
  // Each run's table, then its figures under it.
  for (const auto& r : cmp.runs) {
    md << run_markdown(r);
    const fs::path dir = r.name.empty() ? out : out / r.name;
    fs::create_directories(dir);
    auto figures = compare_figures(load_run(r.a), load_run(r.b));
    for (auto& f : figures) {
      const fs::path path = dir / f.file;
      f.figure.save(path);
      written.push_back(path);
      const std::string rel = r.name.empty() ? f.file : r.name + "/" + f.file;
      md << "![" << rel << "](" << rel << ")\n\n" << f.caption << "\n\n";
      if (!f.numbers.empty()) {
        md << "| quantity | value |\n|---|---|\n";
        for (const auto& [what, value] : f.numbers) md << "| " << what << " | " << value << " |\n";
        md << "\n";
      }
    }
  }
  const fs::path md_path = out / "compare.md";
  write_text(md_path, md.str());
  written.push_back(md_path);
  const fs::path html_path = out / "compare.html";
  write_text(html_path, report_html(md.str(), out));
  written.push_back(html_path);
  return written;
}

}  // namespace safeprio::reports
