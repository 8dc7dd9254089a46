// safeprio.Scenario, safeprio.Problem and safeprio.Rollout.
#include "bindings.hpp"

#include "safeprio/engine/experiment/audit_document.hpp"
#include "safeprio/engine/scenario/params.hpp"

#include <limits>
#include <mutex>

namespace safeprio::python {
namespace {

/// One rollout's result with its scenario, for the views on its time series.
struct RolloutView {
  std::shared_ptr<const engine::ScenarioModel> model;
  engine::RolloutResult result;

  /// Columns [begin, begin + count) of the recorded series (t, q, q̇, u, α,
  /// task errors, distances, task positions, in that order:
  /// engine/rollout/rollout.hpp).
  Array block(std::size_t begin, std::size_t count) const {
    const engine::TimeSeries& s = result.series;
    const std::size_t rows = s.rows();
    Array out({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(count)});
    auto view = out.mutable_unchecked<2>();
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t c = 0; c < count; ++c)
        view(static_cast<py::ssize_t>(r), static_cast<py::ssize_t>(c)) = s.at(r, begin + c);
    return out;
  }
  std::size_t dof() const { return static_cast<std::size_t>(model->dof()); }
  std::size_t tasks() const { return model->scenario().tasks.size(); }
  std::size_t distances() const { return model->check_point_labels().size() * model->scenario().obstacles.size(); }
  void require_series() const {
    if (result.series.columns.empty())
      throw std::invalid_argument("this rollout was not recorded (record_stride=0): no time series");
  }
  Array column_block(std::size_t begin, std::size_t count) const {
    require_series();
    return block(begin, count);
  }
};

class ProblemHandle {
 public:
  ProblemHandle(ScenarioHandle scenario, int threads)
      : scenario_(std::move(scenario)),
        problem_(std::make_unique<engine::RolloutProblem>(*scenario_.model)),
        batch_(std::make_unique<engine::BatchEvaluator>(*problem_, threads)) {}

  const ScenarioHandle& scenario() const { return scenario_; }
  const engine::RolloutProblem& problem() const { return *problem_; }
  const engine::BatchEvaluator& batch() const { return *batch_; }

  /// The rows of X checked as the CLI checks --params, then evaluated.
  std::vector<optimize::Evaluation> evaluate(const Array& x, optimize::EvaluationMode mode) const {
    const engine::Scenario& s = scenario_.scenario();
    std::vector<Eigen::VectorXd> rows = rows_of(x, s.parameter_count(), "X");
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const std::vector<double> values(rows[i].data(), rows[i].data() + rows[i].size());
      engine::checked_params(s, values, x.ndim() == 1 ? "X" : "X[" + std::to_string(i) + "]");
    }
    std::vector<optimize::Evaluation> out;
    if (rows.empty()) return out;
    std::atomic<bool> cancel{false};
    run_interruptible([&] { out = batch_->evaluate(rows, mode, &cancel); }, cancel);
    return out;
  }

  /// The whole-geometry audits of the rows of X (docs/GEOMETRY.md), on the
  /// evaluator's threads; the robot's collision geometry is loaded once, on
  /// the first call.
  std::vector<engine::GeometryAudit> audit(const Array& x) const {
    const engine::Scenario& s = scenario_.scenario();
    std::vector<engine::LabelledParams> solutions;
    const std::vector<Eigen::VectorXd> rows = rows_of(x, s.parameter_count(), "X");
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const std::string label = x.ndim() == 1 ? "X" : "X[" + std::to_string(i) + "]";
      solutions.emplace_back(label, std::vector<double>(rows[i].data(), rows[i].data() + rows[i].size()));
      engine::checked_params(s, solutions.back().second, label);  // evaluate's message
    }
    py::gil_scoped_release release;
    {
      const std::lock_guard<std::mutex> lock(geometry_mutex_);
      if (!geometry_) geometry_ = std::make_unique<engine::ScenarioModel>(s, /*with_geometry=*/true);
    }
    return engine::audit_solutions(*geometry_, solutions, "Problem.audit", batch_->threads());
  }

 private:
  ScenarioHandle scenario_;
  std::unique_ptr<engine::RolloutProblem> problem_;
  std::unique_ptr<engine::BatchEvaluator> batch_;
  mutable std::mutex geometry_mutex_;
  mutable std::unique_ptr<engine::ScenarioModel> geometry_;
};

std::vector<std::string> task_names(const engine::Scenario& s) {
  std::vector<std::string> names;
  for (const auto& t : s.tasks) names.push_back(t.name);
  return names;
}

}  // namespace

void bind_scenario(py::module_& m) {
  py::class_<ScenarioHandle>(m, "Scenario", R"doc(
A scenario file (YAML) or a bundled scenario's name, loaded as the CLI loads it.

``Scenario("rb1")`` reads the bundled ``share/safeprio/scenarios/rb1.yaml``
(``$SAFEPRIO_DATA_DIR`` overrides where the bundled files are);
``Scenario("my.yaml")`` a file. A bad file raises ``ValueError`` with the CLI's
message (``FILE:LINE: key: reason``). The robot is loaded once and shared by
every ``Problem``, ``Optimizer`` and rollout made from the scenario.
)doc")
      .def(py::init(&load_scenario_handle), py::arg("name_or_path"))
      .def_property_readonly("name", [](const ScenarioHandle& h) { return h.scenario().name; }, "The scenario's name.")
      .def_property_readonly("source_file", [](const ScenarioHandle& h) { return h.scenario().source_file; },
                             "The file it was read from.")
      .def_property_readonly("parameter_count", [](const ScenarioHandle& h) { return h.scenario().parameter_count(); },
                             "d: tasks × RBFs per task (task-major).")
      .def_property_readonly("lower", [](const ScenarioHandle& h) { return to_array(h.scenario().bounds().lower); },
                             "Lower corner of the search box, shape (d,).")
      .def_property_readonly("upper", [](const ScenarioHandle& h) { return to_array(h.scenario().bounds().upper); },
                             "Upper corner of the search box, shape (d,).")
      .def_property_readonly(
          "start",
          [](const ScenarioHandle& h) -> py::object {
            const auto& start = h.scenario().optimizer.start;
            if (start.size() == 0) return py::none();
            return to_array(start);
          },
          "optimizer.start, shape (d,), or None when the scenario has none.")
      .def_property_readonly("constraint_count", [](const ScenarioHandle& h) { return h.model->constraint_count(); },
                             "m: the length of the constraint vector.")
      .def_property_readonly("constraint_names", [](const ScenarioHandle& h) { return h.model->constraint_names(); },
                             "The m constraint names, in the order of G's columns (q_lower_<joint>, ..., "
                             "dist_<check point>__<obstacle>).")
      .def_property_readonly("constraint_families",
                             [](const ScenarioHandle& h) { return h.model->constraints().families(); },
                             "Per constraint its family: joint_position, joint_velocity, torque or distance.")
      .def_property_readonly("task_names", [](const ScenarioHandle& h) { return task_names(h.scenario()); },
                             "The tasks' names, in priority-parameter order.")
      .def_property_readonly("joint_names", [](const ScenarioHandle& h) { return h.model->robot().joint_names(); },
                             "The simulated joints, in the order of q.")
      .def_property_readonly("check_points", [](const ScenarioHandle& h) { return h.model->check_point_labels(); },
                             "The check points' labels.")
      .def_property_readonly("robust", [](const ScenarioHandle& h) { return h.scenario().robustness.present; },
                             "True with a robustness section: evaluate() aggregates K rollouts.")
      .def_property_readonly("rollouts",
                             [](const ScenarioHandle& h) {
                               return h.scenario().robustness.present ? h.scenario().robustness.rollouts : 1;
                             },
                             "K: rollouts per evaluation (1 without a robustness section).")
      .def_property_readonly("algorithm", [](const ScenarioHandle& h) { return h.scenario().optimizer.algorithm; },
                             "optimizer.algorithm.")
      .def_property_readonly("budget", [](const ScenarioHandle& h) { return h.scenario().optimizer.budget; },
                             "optimizer.budget: evaluations per repetition.")
      .def_property_readonly("repetitions", [](const ScenarioHandle& h) { return h.scenario().repetitions; },
                             "repetitions.")
      .def_property_readonly("seed", [](const ScenarioHandle& h) { return h.scenario().seed; }, "The run seed.")
      .def_property_readonly("yaml", [](const ScenarioHandle& h) { return engine::to_yaml(h.scenario()); },
                             "The effective scenario as YAML: what a run writes as config.yaml.")
      .def("__repr__", [](const ScenarioHandle& h) {
        return "<safeprio.Scenario '" + h.scenario().name + "': " + std::to_string(h.scenario().parameter_count()) +
               " parameters, " + std::to_string(h.model->constraint_count()) + " constraints>";
      });

  py::class_<RolloutView>(m, "Rollout", R"doc(
One recorded rollout (``Problem.rollout``): the numbers of a run's
best_rollout.csv as numpy arrays, one row per recorded control step.
)doc")
      .def_property_readonly("fitness", [](const RolloutView& r) { return r.result.fitness; }, "φ (maximized).")
      .def_property_readonly("constraints", [](const RolloutView& r) { return to_array(r.result.constraints); },
                             "The aggregated constraint values g, shape (m,); g > 0 is a violation.")
      .def_property_readonly("constraint_names", [](const RolloutView& r) { return r.model->constraint_names(); })
      .def_property_readonly("violated", [](const RolloutView& r) { return r.result.violated_count(); },
                             "Number of violated constraints.")
      .def_property_readonly("feasible", [](const RolloutView& r) { return r.result.feasible(); })
      .def_property_readonly("status", [](const RolloutView& r) { return r.result.status; },
                             "Empty, or why the rollout ended early (diverged, stopped).")
      .def_property_readonly("diverged", [](const RolloutView& r) { return r.result.diverged; })
      .def_property_readonly("steps", [](const RolloutView& r) { return r.result.steps; }, "Control steps simulated.")
      .def_property_readonly("columns", [](const RolloutView& r) { return r.result.series.columns; },
                             "Column names of `data` (the header of best_rollout.csv).")
      .def_property_readonly(
          "data", [](const RolloutView& r) { return r.column_block(0, r.result.series.columns.size()); },
          "Every recorded column, shape (rows, len(columns)).")
      .def_property_readonly("time", [](const RolloutView& r) { return r.column_block(0, 1).attr("ravel")(); },
                             "t in s, shape (rows,).")
      .def_property_readonly("q", [](const RolloutView& r) { return r.column_block(1, r.dof()); },
                             "Joint positions (rad or m), shape (rows, dof).")
      .def_property_readonly("qd", [](const RolloutView& r) { return r.column_block(1 + r.dof(), r.dof()); },
                             "Joint velocities, shape (rows, dof).")
      .def_property_readonly("torques", [](const RolloutView& r) { return r.column_block(1 + 2 * r.dof(), r.dof()); },
                             "Commanded torques u (N m), shape (rows, dof).")
      .def_property_readonly("alpha", [](const RolloutView& r) { return r.column_block(1 + 3 * r.dof(), r.tasks()); },
                             "Soft priorities α_i(t), shape (rows, tasks).")
      .def_property_readonly(
          "task_errors", [](const RolloutView& r) { return r.column_block(1 + 3 * r.dof() + r.tasks(), r.tasks()); },
          "Norm of each task's error, shape (rows, tasks).")
      .def_property_readonly(
          "distances",
          [](const RolloutView& r) { return r.column_block(1 + 3 * r.dof() + 2 * r.tasks(), r.distances()); },
          "Check point × obstacle distances (m), shape (rows, check points × obstacles).")
      .def(
          "column",
          [](const RolloutView& r, const std::string& name) {
            r.require_series();
            std::size_t c = 0;
            try {
              c = r.result.series.column(name);
            } catch (const std::out_of_range&) {
              throw py::key_error("no column '" + name + "' in the rollout");
            }
            return r.block(c, 1).attr("ravel")();
          },
          py::arg("name"), "One column by name, shape (rows,).")
      .def("__repr__", [](const RolloutView& r) {
        return "<safeprio.Rollout fitness " + std::to_string(r.result.fitness) + ", " +
               std::to_string(r.result.violated_count()) + " violated, " + std::to_string(r.result.series.rows()) +
               " rows>";
      });

  py::class_<ProblemHandle>(m, "Problem", R"doc(
The scenario's rollout as a constrained black-box problem, evaluated on the
batch evaluator's threads (the CLI's ``safeprio optimize``), with the GIL
released.

``evaluate(X)`` returns ``(phi, G)``: the fitness φ (maximized) and the
constraint values (feasible when every ``G[i, j] <= 0``), bit for bit what
``safeprio simulate`` and ``safeprio optimize`` compute for those points, for
any thread count. Robust scenarios aggregate their K rollouts as the CLI does.
Ctrl-C raises ``KeyboardInterrupt`` once the running candidates finish.
)doc")
      .def(py::init<ScenarioHandle, int>(), py::arg("scenario"), py::arg("threads") = 0,
           "threads: worker threads (0: all cores); results do not depend on it.")
      .def_property_readonly("scenario", &ProblemHandle::scenario)
      .def_property_readonly("threads", [](const ProblemHandle& p) { return p.batch().threads(); })
      .def_property_readonly("dimension", [](const ProblemHandle& p) { return p.problem().dimension(); })
      .def_property_readonly("constraint_count", [](const ProblemHandle& p) { return p.problem().constraint_count(); })
      .def_property_readonly("lower", [](const ProblemHandle& p) { return to_array(p.problem().bounds().lower); })
      .def_property_readonly("upper", [](const ProblemHandle& p) { return to_array(p.problem().bounds().upper); })
      .def_property_readonly("simulated_steps", [](const ProblemHandle& p) { return p.problem().simulated_steps(); },
                             "Control steps simulated by this problem so far.")
      .def(
          "evaluate",
          [](const ProblemHandle& p, const Array& x, const std::string& mode, bool status) -> py::object {
            const std::vector<optimize::Evaluation> evaluations = p.evaluate(x, parse_mode(mode));
            const auto n = static_cast<py::ssize_t>(x.ndim() == 1 ? 1 : x.shape(0));
            const auto count = static_cast<py::ssize_t>(p.problem().constraint_count());
            Array phi(n);
            Array g({n, count});
            py::list statuses;
            auto f = phi.mutable_unchecked<1>();
            auto gv = g.mutable_unchecked<2>();
            for (py::ssize_t i = 0; i < n; ++i) {
              const optimize::Evaluation& e = evaluations[static_cast<std::size_t>(i)];
              f(i) = e.objective_evaluated ? engine::fitness_from_objective(e.f)
                                           : std::numeric_limits<double>::quiet_NaN();
              for (py::ssize_t j = 0; j < count; ++j) gv(i, j) = e.g[static_cast<std::size_t>(j)];
              statuses.append(e.status);
            }
            py::object phi_out = phi, g_out = g;
            if (x.ndim() == 1) {
              phi_out = py::float_(f(0));
              g_out = g.attr("reshape")(count);
            }
            if (status) return py::make_tuple(phi_out, g_out, x.ndim() == 1 ? statuses[0] : py::object(statuses));
            return py::make_tuple(phi_out, g_out);
          },
          py::arg("X"), py::arg("mode") = "full", py::arg("status") = false, R"doc(
Evaluates the rows of X, shape (n, d) (or one point, shape (d,)).

Returns ``(phi, G)`` with phi of shape (n,) and G of shape (n, m) (a float
and shape (m,) for one point); with ``status=True`` also the status strings
("" or why a rollout ended early). Every value must be finite and inside the
box, else ``ValueError`` with the CLI's message for ``--params``.

mode: ``"full"`` (every rollout to its end) or ``"constraints_first"``, the
CLI's early stop for methods that need feasibility first: with the
scenario's ``episode.stop_at_first_violation`` a rollout stops at its first
violated sample; phi is then NaN and G holds lower bounds (the violated ones
> 0). Robust scenarios then run their rollouts in chunks and stop after a
violated chunk. ``"margins"``: as ``"constraints_first"``, and every G[i, j]
the signed worst value constraint j reached over the rollout's samples
(whatever the scenario's aggregation), so that a safe point tells how far it
is from each limit: the mode of the safe-exploration methods.
)doc")
      .def(
          "rollout",
          [](const ProblemHandle& p, const Array& x, int k, int record_stride) {
            const engine::Scenario& s = p.scenario().scenario();
            const Eigen::VectorXd v = vector_of(x, "x");
            const Eigen::VectorXd params =
                engine::checked_params(s, std::vector<double>(v.data(), v.data() + v.size()), "x");
            if (k < 0 || k >= p.problem().rollouts())
              throw std::invalid_argument("k: expected a rollout index from 0 to " +
                                          std::to_string(p.problem().rollouts() - 1) + ", got " + std::to_string(k));
            if (record_stride < 0)
              throw std::invalid_argument("record_stride: expected a non-negative integer, got " +
                                          std::to_string(record_stride));
            RolloutView view{p.scenario().model, {}};
            {
              py::gil_scoped_release release;
              const engine::RolloutOptions options{false, record_stride};
              view.result = k == 0 ? p.problem().rollout(params, options) : p.problem().rollout(k, params, options);
            }
            return view;
          },
          py::arg("x"), py::arg("k") = 0, py::arg("record_stride") = 10, R"doc(
One full, recorded rollout of x (what ``safeprio simulate --out`` writes and
a run's best_rollout.csv holds, at the same record_stride 10 by default).
k: rollout k of a robust scenario (0: the nominal robot).
)doc")
      .def(
          "audit",
          [](const ProblemHandle& p, const Array& x) -> py::object {
            const std::vector<engine::GeometryAudit> audits = p.audit(x);
            if (x.ndim() == 1) return to_python(audits.front().json());
            py::list out;
            for (const auto& a : audits) out.append(to_python(a.json()));
            return out;
          },
          py::arg("X"), R"doc(
The whole-geometry audit of the rows of X (one point: shape (d,)), what
``safeprio audit`` finds: the nominal rollout re-simulated with every link's
collision shapes, the closest approach of each link to each obstacle (and
of the scenario's self pairs) and when, whatever the scenario constrains.
A dict per point (a list of them for shape (n, d)): ``touches`` (a link at
distance <= 0), ``summary`` (one line), ``obstacles`` and ``self`` (per
pair ``link``, ``distance_m`` (< 0 inside), ``time_s``, ``point_m``),
``not_checked`` (moving links without shapes), ``fitness``,
``violated_constraints``. Points are checked as for ``evaluate``; a robot
whose collision geometry does not load raises ``ValueError``. Runs on the
problem's threads with the GIL released.
)doc");
}

}  // namespace safeprio::python
