// Shared pieces of the `safeprio` Python module (python/src/*.cpp): the
// scenario and problem holders, conversions between numpy arrays, JSON and
// Eigen, and the interruptible wait for work run with the GIL released.
#pragma once

#include "safeprio/engine/batch/batch_evaluator.hpp"
#include "safeprio/engine/batch/rollout_problem.hpp"
#include "safeprio/engine/scenario/assets.hpp"
#include "safeprio/engine/scenario/scenario_model.hpp"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace safeprio::python {

namespace py = pybind11;

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A loaded scenario: the ScenarioModel shared by every Problem, rollout and
/// optimizer made from it.
struct ScenarioHandle {
  std::shared_ptr<const engine::ScenarioModel> model;
  const engine::Scenario& scenario() const { return model->scenario(); }
};

/// Loads a scenario file or bundled name as the CLI does (the bundled assets
/// beside the module, or $SAFEPRIO_DATA_DIR).
ScenarioHandle load_scenario_handle(const std::string& name_or_path);
/// The file a scenario argument names (a file, else a bundled name), as the
/// CLI resolves it; std::invalid_argument with the CLI's message otherwise.
std::string resolve_scenario_file(const std::string& name_or_path);
/// The same scenario with the CLI's overrides of `safeprio optimize`
/// (--algo, --budget, --reps, --seed); None keeps the scenario's value.
engine::Scenario with_overrides(const engine::Scenario& scenario, const std::optional<std::string>& algo,
                                const std::optional<long>& budget, const std::optional<int>& reps,
                                const std::optional<std::uint64_t>& seed);

/// The data directory's search result for this module.
engine::DataDir module_data_dir();

/// Copies a 1-D array (or the rows of a 2-D one) into Eigen vectors.
std::vector<Eigen::VectorXd> rows_of(const Array& x, int dimension, const std::string& name);
Eigen::VectorXd vector_of(const Array& x, const std::string& name);
Array to_array(const Eigen::VectorXd& v);
Array to_array(const std::vector<double>& v);
Array to_array(const Eigen::MatrixXd& m);

/// JSON ↔ Python objects (through the json module: numbers round-trip).
py::object to_python(const nlohmann::json& j);
nlohmann::json to_json(const py::handle& object);

/// "full" / "constraints_first" / "margins" ↔ optimize::EvaluationMode.
optimize::EvaluationMode parse_mode(const std::string& mode);
const char* mode_name(optimize::EvaluationMode mode);

/// Runs `work` on another thread with the GIL released, while this thread
/// polls for signals every few ms. On Ctrl-C `cancel` is set, the work is
/// awaited (it must stop soon after) and the pending KeyboardInterrupt is
/// raised. Must be called with the GIL held.
void run_interruptible(const std::function<void()>& work, std::atomic<bool>& cancel);

void bind_scenario(py::module_& m);
void bind_optimizers(py::module_& m);
void bind_runs(py::module_& m);

}  // namespace safeprio::python
