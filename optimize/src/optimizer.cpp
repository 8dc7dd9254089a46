#include "safeprio/optimize/optimizer.hpp"

#include "builtin_optimizers.hpp"

#include <map>
#include <mutex>
#include <stdexcept>

namespace safeprio::optimize {
namespace {

struct BuiltinOptimizer {
  const char* name;
  std::unique_ptr<Optimizer> (*factory)(const OptimizerSettings&);
};

// Every method shipped with the library. Adding one: declare its factory in
// builtin_optimizers.hpp and add a row here.
constexpr BuiltinOptimizer kBuiltinOptimizers[] = {
    {"cmaes", &detail::make_cmaes_optimizer},
    {"cmaes-vanilla", &detail::make_cmaes_vanilla_optimizer},
    {"cmaes-adaptive", &detail::make_cmaes_adaptive_optimizer},
    {"cmaes11-constrained", &detail::make_cmaes11_constrained_optimizer},
    {"cmaes11-restarts", &detail::make_cmaes11_restarts_optimizer},
    {"cmaes11-calibrated", &detail::make_cmaes11_calibrated_optimizer},
    {"slsqp", &detail::make_slsqp_optimizer},
    {"safe-cmaes", &detail::make_safe_cmaes_optimizer},
    {"safe-trust", &detail::make_safe_trust_optimizer},
};

class Registry {
 public:
  static Registry& instance() {
    static Registry registry;
    return registry;
  }

  void add(const std::string& name, OptimizerFactory factory) {
    if (name.empty()) throw std::invalid_argument("register_optimizer: empty method name");
    if (!factory) throw std::invalid_argument("register_optimizer: empty factory for '" + name + "'");
    std::lock_guard lock(mutex_);
    factories_[name] = std::move(factory);
  }

  OptimizerFactory find(const std::string& name) const {
    std::lock_guard lock(mutex_);
    const auto it = factories_.find(name);
    if (it != factories_.end()) return it->second;
    std::string known;
    for (const auto& [k, v] : factories_) known += (known.empty() ? "" : ", ") + k;
    throw std::invalid_argument("unknown optimizer '" + name + "' (known: " + known + ")");
  }

  std::vector<std::string> names() const {
    std::lock_guard lock(mutex_);
    std::vector<std::string> out;
    for (const auto& [k, v] : factories_) out.push_back(k);
    return out;
  }

 private:
  Registry() {
    for (const auto& builtin : kBuiltinOptimizers) factories_[builtin.name] = builtin.factory;
  }

  mutable std::mutex mutex_;
  std::map<std::string, OptimizerFactory> factories_;
};

}  // namespace

std::unique_ptr<Optimizer> make_optimizer(const std::string& name, const OptimizerSettings& settings) {
  return Registry::instance().find(name)(settings);
}

std::vector<std::string> optimizer_names() { return Registry::instance().names(); }

void register_optimizer(const std::string& name, OptimizerFactory factory) {
  Registry::instance().add(name, std::move(factory));
}

OptimizerResult run(Optimizer& optimizer, const Problem& problem, const IterationCallback& on_iteration) {
  const EvaluationMode mode = optimizer.evaluation_mode();
  std::vector<Evaluation> evaluations;
  while (optimizer.stop().empty()) {
    const std::vector<Eigen::VectorXd> candidates = optimizer.ask();
    evaluations.clear();
    for (const auto& x : candidates) {
      if (x.size() != problem.dimension())
        throw std::logic_error(optimizer.name() + " asked for a point of dimension " + std::to_string(x.size()) +
                               " on problem " + problem.name() + " of dimension " +
                               std::to_string(problem.dimension()));
      Evaluation e = problem.evaluate(x, mode);
      // A problem that ignores kConstraintsFirst still gives a valid answer; a
      // problem that skips the objective of a feasible point does not.
      if (!e.objective_evaluated && (!constraints_first(mode) || e.feasible()))
        throw std::logic_error("problem " + problem.name() + " skipped the objective of a point it must evaluate");
      evaluations.push_back(std::move(e));
    }
    optimizer.tell(candidates, evaluations);  // rejects an infeasible start with std::invalid_argument
    if (on_iteration) on_iteration(optimizer);
  }
  return optimizer.result();
}

}  // namespace safeprio::optimize
