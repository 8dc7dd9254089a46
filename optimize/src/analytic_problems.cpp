// The analytic constrained benchmarks of the paper (Sec. IV, docs/PAPER.md §4; Arnold & Hansen
// 2012; g06, g07, g09, g10 and HB = g04 of the CEC 2006 suite).
//
// Optima: the published points (CEC 2006 best-known solutions) polished into
// the exact local solution of the problems as written here. Each x* solves the
// KKT system of its active set (active constraints and box faces, all
// multipliers > 0) by Newton's method in 60-digit arithmetic from the
// published point, and is quoted with 21 significant digits; f* is f(x*) from
// the same computation. Rounded to doubles, every constraint holds at x* to
// 1e-9 absolute (analytic_problems_test checks it). The published digits alone
// are not enough: g10's published x* violates g4 by 3.7e-5 and g5 by 3.7e-4.
// Shifts from the published points: g06, HB < 3e-15; g07, g09 < 1e-7; g10
// up to 1.1e-5 (g10 is flat along a direction that trades x2 for x3: a
// published feasible g10 point 1.5e-5 away is worse by only 3.6e-12 in f).
//
// Box choices that the sources leave open (documented project choices):
// - TR2: [-100, 100]^2 (start (50, 50) is well inside).
// - 2.40, 2.41: x >= 0 are five explicit constraints (Schwefel's formulation,
//   6 constraints in all) inside the box [-1e4, 1e4]^5, so that the optimizers'
//   constraint handling, not their box handling, meets them.
#include "safeprio/optimize/analytic_problems.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace safeprio::optimize {
namespace {

using ObjectiveFn = double (*)(const double* x);
/// Writes the problem's constraint values g[0..m) (g <= 0 feasible).
using ConstraintFn = void (*)(const double* x, double* g);

struct AnalyticSpec {
  std::string name;
  int constraints = 0;
  Eigen::VectorXd lower, upper;
  Eigen::VectorXd x_star;
  double f_star = 0.0;
  std::optional<Eigen::VectorXd> start;
  ObjectiveFn f = nullptr;
  ConstraintFn g = nullptr;
};

class AnalyticProblem final : public Problem {
 public:
  explicit AnalyticProblem(AnalyticSpec spec) : spec_(std::move(spec)) {}

  std::string name() const override { return spec_.name; }
  int dimension() const override { return static_cast<int>(spec_.lower.size()); }
  int constraint_count() const override { return spec_.constraints; }
  Bounds bounds() const override { return {spec_.lower, spec_.upper}; }

  Evaluation evaluate(const Eigen::VectorXd& x, EvaluationMode mode) const override {
    if (x.size() != dimension()) {
      throw std::invalid_argument("problem " + spec_.name + ": point has dimension " +
                                  std::to_string(x.size()) + ", expected " +
                                  std::to_string(dimension()));
    }
    Evaluation e;
    e.g.resize(static_cast<std::size_t>(spec_.constraints));
    spec_.g(x.data(), e.g.data());
    if (constraints_first(mode) && !e.feasible()) {
      e.objective_evaluated = false;
      return e;
    }
    e.f = spec_.f(x.data());
    return e;
  }

  std::optional<Eigen::VectorXd> optimum() const override { return spec_.x_star; }
  std::optional<double> optimal_value() const override { return spec_.f_star; }
  std::optional<Eigen::VectorXd> published_start() const override { return spec_.start; }

 private:
  AnalyticSpec spec_;
};

Eigen::VectorXd vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double value : values) v[i++] = value;
  return v;
}

double sq(double v) { return v * v; }

AnalyticSpec g06() {
  AnalyticSpec s;
  s.name = "g06";
  s.constraints = 2;
  s.lower = vec({13.0, 0.0});
  s.upper = vec({100.0, 100.0});
  s.x_star = vec({14.095, 0.842960789215478184125});
  s.f_star = -6961.81387558013927760;
  s.f = [](const double* x) { return std::pow(x[0] - 10.0, 3) + std::pow(x[1] - 20.0, 3); };
  s.g = [](const double* x, double* g) {
    g[0] = -sq(x[0] - 5.0) - sq(x[1] - 5.0) + 100.0;
    g[1] = sq(x[0] - 6.0) + sq(x[1] - 5.0) - 82.81;
  };
  return s;
}

AnalyticSpec g07() {
  AnalyticSpec s;
  s.name = "g07";
  s.constraints = 8;
  s.lower = Eigen::VectorXd::Constant(10, -10.0);
  s.upper = Eigen::VectorXd::Constant(10, 10.0);
  s.x_star = vec({2.17199637125545525544, 2.36368297369727982168, 8.77392573847685040253,
                  5.09598448794845275508, 0.990654764963859158827, 1.43057397893631589454,
                  1.32164420816170330318, 9.8287258078863210866, 8.2800916700983458182,
                  8.37592666392132334544});
  s.f_star = 24.3062090681798092861;
  s.start = vec({2.2222, 3.7037, 6.6667, 8.8889, 0.0, 6.6667, 0.0, 0.0, 6.6667, 6.6667});
  s.f = [](const double* x) {
    return sq(x[0]) + sq(x[1]) + x[0] * x[1] - 14.0 * x[0] - 16.0 * x[1] + sq(x[2] - 10.0) +
           4.0 * sq(x[3] - 5.0) + sq(x[4] - 3.0) + 2.0 * sq(x[5] - 1.0) + 5.0 * sq(x[6]) +
           7.0 * sq(x[7] - 11.0) + 2.0 * sq(x[8] - 10.0) + sq(x[9] - 7.0) + 45.0;
  };
  s.g = [](const double* x, double* g) {
    g[0] = -105.0 + 4.0 * x[0] + 5.0 * x[1] - 3.0 * x[6] + 9.0 * x[7];
    g[1] = 10.0 * x[0] - 8.0 * x[1] - 17.0 * x[6] + 2.0 * x[7];
    g[2] = -8.0 * x[0] + 2.0 * x[1] + 5.0 * x[8] - 2.0 * x[9] - 12.0;
    g[3] = 3.0 * sq(x[0] - 2.0) + 4.0 * sq(x[1] - 3.0) + 2.0 * sq(x[2]) - 7.0 * x[3] - 120.0;
    g[4] = 5.0 * sq(x[0]) + 8.0 * x[1] + sq(x[2] - 6.0) - 2.0 * x[3] - 40.0;
    g[5] = sq(x[0]) + 2.0 * sq(x[1] - 2.0) - 2.0 * x[0] * x[1] + 14.0 * x[4] - 6.0 * x[5];
    g[6] = 0.5 * sq(x[0] - 8.0) + 2.0 * sq(x[1] - 4.0) + 3.0 * sq(x[4]) - x[5] - 30.0;
    g[7] = -3.0 * x[0] + 6.0 * x[1] + 12.0 * sq(x[8] - 8.0) - 7.0 * x[9];
  };
  return s;
}

AnalyticSpec g09() {
  AnalyticSpec s;
  s.name = "g09";
  s.constraints = 4;
  s.lower = Eigen::VectorXd::Constant(7, -10.0);
  s.upper = Eigen::VectorXd::Constant(7, 10.0);
  s.x_star = vec({2.33049937287956999522, 1.95137237289688897071, -0.477541392388871627848,
                  4.36572623365581015478, -0.624486970526817410402, 1.03813101860795833894,
                  1.5942267116118684511});
  s.f_star = 680.630057374402148954;
  s.start = Eigen::VectorXd::Zero(7);
  s.f = [](const double* x) {
    return sq(x[0] - 10.0) + 5.0 * sq(x[1] - 12.0) + std::pow(x[2], 4) + 3.0 * sq(x[3] - 11.0) +
           10.0 * std::pow(x[4], 6) + 7.0 * sq(x[5]) + std::pow(x[6], 4) - 4.0 * x[5] * x[6] -
           10.0 * x[5] - 8.0 * x[6];
  };
  s.g = [](const double* x, double* g) {
    g[0] = -127.0 + 2.0 * sq(x[0]) + 3.0 * std::pow(x[1], 4) + x[2] + 4.0 * sq(x[3]) + 5.0 * x[4];
    g[1] = -282.0 + 7.0 * x[0] + 3.0 * x[1] + 10.0 * sq(x[2]) + x[3] - x[4];
    g[2] = -196.0 + 23.0 * x[0] + sq(x[1]) + 6.0 * sq(x[5]) - 8.0 * x[6];
    g[3] = 4.0 * sq(x[0]) + sq(x[1]) - 3.0 * x[0] * x[1] + 2.0 * sq(x[2]) + 5.0 * x[5] - 11.0 * x[6];
  };
  return s;
}

AnalyticSpec g10() {
  AnalyticSpec s;
  s.name = "g10";
  s.constraints = 6;
  s.lower = vec({100.0, 1000.0, 1000.0, 10.0, 10.0, 10.0, 10.0, 10.0});
  s.upper = vec({1e4, 1e4, 1e4, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0});
  s.x_star = vec({579.306684425355105432, 1359.97066805165505386, 5109.97066805165505386,
                  182.017699581119917605, 295.601173277933797846, 217.982300418880082395,
                  286.416526303186119759, 395.601173277933797846});
  s.f_star = 7049.24802052866521315;
  s.f = [](const double* x) { return x[0] + x[1] + x[2]; };
  s.g = [](const double* x, double* g) {
    g[0] = -1.0 + 0.0025 * (x[3] + x[5]);
    g[1] = -1.0 + 0.0025 * (x[4] + x[6] - x[3]);
    g[2] = -1.0 + 0.01 * (x[7] - x[4]);
    g[3] = -x[0] * x[5] + 833.33252 * x[3] + 100.0 * x[0] - 83333.333;
    g[4] = -x[1] * x[6] + 1250.0 * x[4] + x[1] * x[3] - 1250.0 * x[3];
    g[5] = -x[2] * x[7] + 1250000.0 + x[2] * x[4] - 2500.0 * x[4];
  };
  return s;
}

// Himmelblau's problem with the three double-sided constraints as six
// inequalities. Coefficient 0.0006262 in h1 (not Himmelblau's 0.00026 that the
// authors' code has): it is the value for which the published x* is optimal.
AnalyticSpec hb() {
  AnalyticSpec s;
  s.name = "HB";
  s.constraints = 6;
  s.lower = vec({78.0, 33.0, 27.0, 27.0, 27.0});
  s.upper = vec({102.0, 45.0, 45.0, 45.0, 45.0});
  s.x_star = vec({78.0, 33.0, 29.9952560256815987605, 45.0, 36.7758129057882048944});
  s.f_star = -30665.5386717833158983;
  s.start = vec({90.0, 35.0, 36.0, 36.0, 36.0});
  s.f = [](const double* x) {
    return 5.3578547 * sq(x[2]) + 0.8356891 * x[0] * x[4] + 37.293239 * x[0] - 40792.141;
  };
  s.g = [](const double* x, double* g) {
    const double h1 =
        85.334407 + 0.0056858 * x[1] * x[4] + 0.0006262 * x[0] * x[3] - 0.0022053 * x[2] * x[4];
    const double h2 =
        80.51249 + 0.0071317 * x[1] * x[4] + 0.0029955 * x[0] * x[1] + 0.0021813 * sq(x[2]);
    const double h3 =
        9.300961 + 0.0047026 * x[2] * x[4] + 0.0012547 * x[0] * x[2] + 0.0019085 * x[2] * x[3];
    g[0] = h1 - 92.0;
    g[1] = -h1;
    g[2] = h2 - 110.0;
    g[3] = 90.0 - h2;
    g[4] = h3 - 25.0;
    g[5] = 20.0 - h3;
  };
  return s;
}

AnalyticSpec tr2() {
  AnalyticSpec s;
  s.name = "TR2";
  s.constraints = 1;
  s.lower = Eigen::VectorXd::Constant(2, -100.0);
  s.upper = Eigen::VectorXd::Constant(2, 100.0);
  s.x_star = vec({1.0, 1.0});
  s.f_star = 2.0;
  s.start = vec({50.0, 50.0});
  s.f = [](const double* x) { return sq(x[0]) + sq(x[1]); };
  s.g = [](const double* x, double* g) { g[0] = 2.0 - x[0] - x[1]; };
  return s;
}

// Schwefel's 2.40/2.41: x_i >= 0 (g_1..g_5) and sum (9+i) x_i <= 50000 (g_6).
void schwefel_constraints(const double* x, double* g) {
  double weighted = 0.0;
  for (int i = 0; i < 5; ++i) {
    g[i] = -x[i];
    weighted += (10.0 + i) * x[i];
  }
  g[5] = weighted - 50000.0;
}

AnalyticSpec schwefel_base(const char* name) {
  AnalyticSpec s;
  s.name = name;
  s.constraints = 6;
  s.lower = Eigen::VectorXd::Constant(5, -1e4);
  s.upper = Eigen::VectorXd::Constant(5, 1e4);
  s.g = schwefel_constraints;
  return s;
}

AnalyticSpec p240() {
  AnalyticSpec s = schwefel_base("2.40");
  s.x_star = vec({5000.0, 0.0, 0.0, 0.0, 0.0});
  s.f_star = -5000.0;
  s.f = [](const double* x) { return -(x[0] + x[1] + x[2] + x[3] + x[4]); };
  return s;
}

AnalyticSpec p241() {
  AnalyticSpec s = schwefel_base("2.41");
  s.x_star = vec({0.0, 0.0, 0.0, 0.0, 50000.0 / 14.0});
  s.f_star = -125000.0 / 7.0;
  s.f = [](const double* x) {
    return -(x[0] + 2.0 * x[1] + 3.0 * x[2] + 4.0 * x[3] + 5.0 * x[4]);
  };
  return s;
}

const std::vector<std::pair<std::string, AnalyticSpec (*)()>>& catalogue() {
  static const std::vector<std::pair<std::string, AnalyticSpec (*)()>> table = {
      {"g06", g06}, {"g07", g07}, {"g09", g09}, {"g10", g10},
      {"HB", hb},   {"TR2", tr2}, {"2.40", p240}, {"2.41", p241}};
  return table;
}

}  // namespace

std::vector<std::string> analytic_problem_names() {
  std::vector<std::string> names;
  for (const auto& [name, make] : catalogue()) names.push_back(name);
  return names;
}

std::unique_ptr<Problem> make_analytic_problem(const std::string& name) {
  for (const auto& [known, make] : catalogue()) {
    if (known == name) return std::make_unique<AnalyticProblem>(make());
  }
  std::string list;
  for (const auto& known : analytic_problem_names()) list += (list.empty() ? "" : ", ") + known;
  throw std::invalid_argument("unknown analytic problem '" + name + "' (known: " + list + ")");
}

}  // namespace safeprio::optimize
