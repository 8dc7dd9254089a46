#include "bindings.hpp"

#include "safeprio/engine/scenario/assets.hpp"

#include <dlfcn.h>

#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace safeprio::python {

engine::DataDir module_data_dir() {
  // This shared object's own path: <dir>/_safeprio*.so, in the build tree
  // (build/python/safeprio, data in build/share/safeprio) or an installed
  // prefix (P/<python dir>/safeprio, data in P/share/safeprio).
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&module_data_dir), &info) == 0 || info.dli_fname == nullptr)
    return engine::find_data_dir({}, "the module (dladdr failed)");
  const std::filesystem::path dir = std::filesystem::absolute(info.dli_fname).parent_path();
  return engine::find_data_dir({(dir / SAFEPRIO_PYTHON_TO_PREFIX / "share" / "safeprio").lexically_normal(),
                                (dir / ".." / ".." / "share" / "safeprio").lexically_normal()},
                               "the module " + std::string(info.dli_fname));
}

std::string resolve_scenario_file(const std::string& name_or_path) {
  // As the CLI's scenario argument (cli/assets.cpp): a file, else a bundled name.
  std::string file = name_or_path;
  if (const std::string error = engine::resolve_bundled(file, "scenarios", ".yaml", module_data_dir()); !error.empty())
    throw std::invalid_argument(error);
  return file;
}

ScenarioHandle load_scenario_handle(const std::string& name_or_path) {
  const std::string file = resolve_scenario_file(name_or_path);
  py::gil_scoped_release release;
  return {std::make_shared<const engine::ScenarioModel>(engine::load_scenario(file))};
}

engine::Scenario with_overrides(const engine::Scenario& scenario, const std::optional<std::string>& algo,
                                const std::optional<long>& budget, const std::optional<int>& reps,
                                const std::optional<std::uint64_t>& seed) {
  engine::Scenario s = scenario;
  if (algo) s.optimizer.algorithm = *algo;
  if (budget) s.optimizer.budget = *budget;
  if (reps) s.repetitions = *reps;
  if (seed) s.seed = *seed;
  return s;
}

std::vector<Eigen::VectorXd> rows_of(const Array& x, int dimension, const std::string& name) {
  if (x.ndim() != 1 && x.ndim() != 2)
    throw std::invalid_argument(name + ": expected an array of shape (n, " + std::to_string(dimension) + ") or (" +
                                std::to_string(dimension) + ",), got " + std::to_string(x.ndim()) + " dimensions");
  const py::ssize_t n = x.ndim() == 1 ? 1 : x.shape(0);
  const py::ssize_t d = x.ndim() == 1 ? x.shape(0) : x.shape(1);
  if (d != dimension)
    throw std::invalid_argument(name + ": expected " + std::to_string(dimension) + " columns (the parameter count), got " +
                                std::to_string(d));
  std::vector<Eigen::VectorXd> rows(static_cast<std::size_t>(n));
  const double* data = x.data();
  for (py::ssize_t i = 0; i < n; ++i) rows[static_cast<std::size_t>(i)] = Eigen::Map<const Eigen::VectorXd>(data + i * d, d);
  return rows;
}

Eigen::VectorXd vector_of(const Array& x, const std::string& name) {
  if (x.ndim() != 1)
    throw std::invalid_argument(name + ": expected a 1-D array, got " + std::to_string(x.ndim()) + " dimensions");
  return Eigen::Map<const Eigen::VectorXd>(x.data(), x.shape(0));
}

Array to_array(const Eigen::VectorXd& v) {
  Array out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

Array to_array(const std::vector<double>& v) {
  Array out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

Array to_array(const Eigen::MatrixXd& m) {
  Array out({m.rows(), m.cols()});
  auto view = out.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) view(i, j) = m(i, j);
  return out;
}

py::object to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

nlohmann::json to_json(const py::handle& object) {
  const std::string text = py::str(py::module_::import("json").attr("dumps")(object, py::arg("allow_nan") = false));
  return nlohmann::json::parse(text);
}

optimize::EvaluationMode parse_mode(const std::string& mode) {
  if (mode == "full") return optimize::EvaluationMode::kFull;
  if (mode == "constraints_first") return optimize::EvaluationMode::kConstraintsFirst;
  if (mode == "margins") return optimize::EvaluationMode::kMargins;
  throw std::invalid_argument("mode: expected 'full', 'constraints_first' or 'margins', got '" + mode + "'");
}

const char* mode_name(optimize::EvaluationMode mode) {
  switch (mode) {
    case optimize::EvaluationMode::kFull: return "full";
    case optimize::EvaluationMode::kConstraintsFirst: return "constraints_first";
    case optimize::EvaluationMode::kMargins: return "margins";
  }
  throw std::logic_error("mode_name: an EvaluationMode without a name");
}

void run_interruptible(const std::function<void()>& work, std::atomic<bool>& cancel) {
  std::mutex mutex;
  std::condition_variable finished;
  bool done = false;
  bool interrupted = false;
  std::exception_ptr error;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        work();
      } catch (...) {
        error = std::current_exception();
      }
      const std::lock_guard lock(mutex);
      done = true;
      finished.notify_one();
    });
    std::unique_lock lock(mutex);
    while (!done) {
      finished.wait_for(lock, std::chrono::milliseconds(20));
      if (done || interrupted) continue;
      lock.unlock();
      {
        // Runs the Python-level handlers of signals received meanwhile
        // (SIGINT: KeyboardInterrupt); only the main thread ever sees one.
        const py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) interrupted = true;
      }
      if (interrupted) cancel.store(true);
      lock.lock();
    }
    lock.unlock();
    worker.join();
  }
  if (interrupted) throw py::error_already_set();
  if (error) std::rethrow_exception(error);
}

}  // namespace safeprio::python
