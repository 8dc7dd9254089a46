// safeprio.optimizers(), safeprio.Optimizer (ask/tell) and safeprio.optimize().
#include "bindings.hpp"

#include "safeprio/engine/experiment/experiment.hpp"
#include "safeprio/engine/experiment/interrupt_scope.hpp"
#include "safeprio/optimize/random.hpp"
#include "safeprio/reports/report.hpp"
#include "safeprio/version.hpp"

#include <iostream>
#include <limits>

namespace safeprio::python {
namespace {

struct OptimizerHandle {
  ScenarioHandle scenario;
  std::string algorithm;
  std::uint64_t seed = 0;
  std::unique_ptr<optimize::Optimizer> optimizer;
};

OptimizerHandle make_handle(const ScenarioHandle& scenario, const std::optional<std::string>& algo, int rep,
                            const std::optional<std::uint64_t>& seed, const std::optional<long>& budget,
                            const py::object& options) {
  if (rep < 0) throw std::invalid_argument("rep: expected a non-negative integer, got " + std::to_string(rep));
  if (budget && *budget < 1)
    throw std::invalid_argument("budget: expected a positive integer, got " + std::to_string(*budget));
  engine::Scenario s = with_overrides(scenario.scenario(), algo, budget, std::nullopt, seed);
  if (!options.is_none()) s.optimizer.options.merge_patch(to_json(options));
  optimize::OptimizerSettings settings = engine::optimizer_settings(s, scenario.model->constraint_count());
  settings.seed = optimize::repetition_seed(s.seed, static_cast<std::uint64_t>(rep));
  OptimizerHandle h{scenario, s.optimizer.algorithm, settings.seed, nullptr};
  h.optimizer = optimize::make_optimizer(s.optimizer.algorithm, settings);
  return h;
}

py::dict result_dict(const optimize::OptimizerResult& r) {
  py::dict d;
  d["x_best"] = to_array(r.x_best);
  d["fitness_best"] = std::isnan(r.f_best) ? r.f_best : engine::fitness_from_objective(r.f_best);
  d["feasible"] = r.feasible;
  d["violation"] = r.violation;
  d["evaluations"] = r.evaluations;
  d["objective_evaluations"] = r.objective_evaluations;
  d["constraint_evaluations"] = r.constraint_evaluations;
  d["iterations"] = r.iterations;
  d["stop_reasons"] = r.stop_reasons;
  return d;
}

const char* status_name(engine::RunStatus status) {
  switch (status) {
    case engine::RunStatus::kComplete: return "complete";
    case engine::RunStatus::kStopped: return "stopped";
    case engine::RunStatus::kInterrupted: return "interrupted";
    case engine::RunStatus::kStopRequested: return "stop_requested";
    case engine::RunStatus::kAlreadyComplete: return "already_complete";
  }
  return "?";
}

py::dict run_optimize(const py::object& scenario, const std::string& out, const std::optional<std::string>& algo,
                      const std::optional<long>& budget, const std::optional<int>& reps,
                      const std::optional<std::uint64_t>& seed, int threads, long checkpoint_every, long stop_after,
                      bool resume, bool force, bool report, bool progress) {
  if (out.empty()) throw std::invalid_argument("out: give the run directory");
  if (budget && *budget < 1)
    throw std::invalid_argument("budget: expected a positive integer, got " + std::to_string(*budget));
  if (reps && *reps < 1) throw std::invalid_argument("reps: expected a positive integer, got " + std::to_string(*reps));
  if (threads < 0) throw std::invalid_argument("threads: expected a non-negative integer, got " + std::to_string(threads));
  if (checkpoint_every < 0)
    throw std::invalid_argument("checkpoint_every: expected a non-negative integer, got " +
                                std::to_string(checkpoint_every));
  if (stop_after < 0)
    throw std::invalid_argument("stop_after: expected a non-negative integer, got " + std::to_string(stop_after));
  // The scenario as `safeprio optimize` reads it: from its file, with the overrides.
  const std::string file = py::isinstance<ScenarioHandle>(scenario)
                               ? scenario.cast<const ScenarioHandle&>().scenario().source_file
                               : resolve_scenario_file(scenario.cast<std::string>());
  engine::ExperimentResult result;
  std::vector<std::filesystem::path> files;
  {
    py::gil_scoped_release release;
    const engine::ScenarioModel model(with_overrides(engine::load_scenario(file), algo, budget, reps, seed));
    engine::ExperimentOptions options;
    options.threads = std::min(threads, engine::max_thread_count());
    options.out_dir = out;
    options.version = kVersion;
    options.progress = progress;
    options.progress_stream = &std::cerr;
    options.checkpoint_every = checkpoint_every;
    options.stop_after = stop_after;
    options.resume = resume;
    options.force = force;
    {
      const engine::InterruptScope scope;
      options.interrupt = &scope.received();
      result = engine::run_experiment(model, options);
    }
    if (report && result.status != engine::RunStatus::kInterrupted) files = reports::write_report(out);
  }
  if (result.status == engine::RunStatus::kInterrupted) {
    // The checkpoint is written; the signal becomes Python's own exception.
    if (result.interrupt_signal == SIGINT) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);
      throw py::error_already_set();
    }
    throw std::runtime_error("interrupted by signal " + std::to_string(result.interrupt_signal) +
                             "; checkpoint written to " + result.checkpoint_file);
  }
  py::dict d;
  d["status"] = status_name(result.status);
  d["out"] = out;
  d["evaluations"] = result.evaluations;
  d["session_evaluations"] = result.session_evaluations;
  d["checkpoint_file"] = result.checkpoint_file;
  if (result.status == engine::RunStatus::kComplete) {
    d["start_fitness"] = result.start.fitness;
    d["best_fitness"] = result.best.fitness;
    d["best_params"] = to_array(result.best_params);
    d["best_constraints"] = to_array(result.best.constraints);
    d["wall_s"] = result.wall_s;
    d["result"] = to_python(result.json);
  }
  py::list report_files;
  for (const auto& f : files) report_files.append(f.string());
  d["report_files"] = report_files;
  return d;
}

}  // namespace

void bind_optimizers(py::module_& m) {
  m.def("optimizers", &optimize::optimizer_names,
        "The names of the registered optimization methods (the CLI's --algo values).");

  py::class_<OptimizerHandle>(m, "Optimizer", R"doc(
One registered method as an ask/tell object, set up as ``safeprio optimize``
sets up repetition ``rep``: the scenario's box, start, initial step
(exploration × box width), budget and options, and the seed
``repetition_seed(seed, rep)``. ``algo``, ``seed`` and ``budget`` override the
scenario's like the CLI's --algo, --seed and --budget; ``options`` (a dict)
is merged into optimizer.options.

A loop with ``Problem.evaluate(X, mode=opt.mode)`` and ``tell`` until
``opt.stop()`` is empty reproduces the CLI's repetition.
)doc")
      .def(py::init(&make_handle), py::arg("scenario"), py::arg("algo") = py::none(), py::arg("rep") = 0,
           py::arg("seed") = py::none(), py::arg("budget") = py::none(), py::arg("options") = py::none())
      .def_property_readonly("name", [](const OptimizerHandle& h) { return h.optimizer->name(); })
      .def_property_readonly("seed", [](const OptimizerHandle& h) { return h.seed; },
                             "The repetition's seed the method was given.")
      .def_property_readonly("mode", [](const OptimizerHandle& h) { return mode_name(h.optimizer->evaluation_mode()); },
                             "How to evaluate the next candidates: 'full', 'constraints_first' or 'margins' (the safe methods).")
      .def_property_readonly("needs_feasible_start",
                             [](const OptimizerHandle& h) { return h.optimizer->needs_feasible_start(); })
      .def(
          "ask",
          [](OptimizerHandle& h) {
            const std::vector<Eigen::VectorXd> x = h.optimizer->ask();
            const auto d = static_cast<Eigen::Index>(h.scenario.scenario().parameter_count());
            Eigen::MatrixXd out(static_cast<Eigen::Index>(x.size()), d);
            for (std::size_t i = 0; i < x.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = x[i].transpose();
            return to_array(out);
          },
          "The next candidates, shape (k, d).")
      .def(
          "tell",
          [](OptimizerHandle& h, const Array& x, const Array& phi, const Array& g, const py::object& status) {
            const int d = h.scenario.scenario().parameter_count();
            const int count = h.scenario.model->constraint_count();
            const std::vector<Eigen::VectorXd> rows = rows_of(x, d, "X");
            const std::size_t n = rows.size();
            if (phi.ndim() != 1 || static_cast<std::size_t>(phi.shape(0)) != n)
              throw std::invalid_argument("phi: expected shape (" + std::to_string(n) + ",)");
            if (g.ndim() != 2 || static_cast<std::size_t>(g.shape(0)) != n || g.shape(1) != count)
              throw std::invalid_argument("G: expected shape (" + std::to_string(n) + ", " + std::to_string(count) + ")");
            std::vector<std::string> statuses(n);
            if (!status.is_none()) {
              statuses = status.cast<std::vector<std::string>>();
              if (statuses.size() != n) throw std::invalid_argument("status: expected " + std::to_string(n) + " strings");
            }
            std::vector<optimize::Evaluation> evaluations(n);
            for (std::size_t i = 0; i < n; ++i) {
              optimize::Evaluation& e = evaluations[i];
              const double f = phi.at(static_cast<py::ssize_t>(i));
              e.objective_evaluated = !std::isnan(f);
              e.f = e.objective_evaluated ? engine::objective_from_fitness(f) : std::numeric_limits<double>::quiet_NaN();
              e.g.assign(g.data(static_cast<py::ssize_t>(i), 0), g.data(static_cast<py::ssize_t>(i), 0) + count);
              e.status = statuses[i];
            }
            h.optimizer->tell(rows, evaluations);
          },
          py::arg("X"), py::arg("phi"), py::arg("G"), py::arg("status") = py::none(), R"doc(
Tells the evaluations of the candidates ``ask`` returned, in that order: phi
(n,) the fitness (maximized; NaN when the objective was skipped, as
``Problem.evaluate`` returns it in 'constraints_first' mode) and G (n, m).
)doc")
      .def("stop", [](const OptimizerHandle& h) { return h.optimizer->stop(); },
           "Reasons to stop (budget, tolerances); empty while the method goes on.")
      .def("result", [](const OptimizerHandle& h) { return result_dict(h.optimizer->result()); },
           "The best point so far: x_best, fitness_best, feasible, violation and the counts.")
      .def("diagnostics",
           [](const OptimizerHandle& h) {
             py::dict d;
             for (const auto& [name, value] : h.optimizer->diagnostics()) d[py::str(name)] = value;
             return d;
           },
           "Method-specific scalars (sigma, axis_ratio, ...): the log.csv columns.")
      .def_property_readonly("mean", [](const OptimizerHandle& h) { return to_array(h.optimizer->mean()); },
                             "The search distribution's mean (empty for methods without one).")
      .def_property_readonly("std",
                             [](const OptimizerHandle& h) { return to_array(h.optimizer->standard_deviations()); },
                             "Per-coordinate standard deviations (empty for methods without them).")
      .def("state", [](const OptimizerHandle& h) { return to_python(h.optimizer->state()); },
           "The full search state (RNG included) as a JSON-compatible dict.")
      .def(
          "set_state", [](OptimizerHandle& h, const py::object& state) { h.optimizer->set_state(to_json(state)); },
          py::arg("state"), "Restores a state() exactly.");

  m.def("optimize", &run_optimize, py::arg("scenario"), py::kw_only(), py::arg("out"), py::arg("algo") = py::none(),
        py::arg("budget") = py::none(), py::arg("reps") = py::none(), py::arg("seed") = py::none(),
        py::arg("threads") = 0, py::arg("checkpoint_every") = 200, py::arg("stop_after") = 0,
        py::arg("resume") = false, py::arg("force") = false, py::arg("report") = true, py::arg("progress") = false,
        R"doc(
``safeprio optimize SCENARIO --out OUT`` from Python: the same run directory
(config.yaml, log.csv, result.json, best_rollout.csv, checkpoint.json while
unfinished) and, with ``report``, the report. The keyword arguments are the
CLI's options (algo, budget, reps, seed, threads, checkpoint_every,
stop_after, resume, force; ``report=False`` is --no-report; ``progress``
prints the progress line on stderr).

Returns a dict: status ('complete', 'stopped' by stop_after, or
'already_complete' for a resume of a finished run), the counts, and for a
complete run best_fitness, best_params, start_fitness and result (result.json).
Ctrl-C checkpoints the run (resume=True continues it) and raises
KeyboardInterrupt.
)doc");
}

}  // namespace safeprio::python
