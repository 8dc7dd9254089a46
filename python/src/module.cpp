// The `safeprio._safeprio` extension module: bindings over the C++ libraries,
// no logic of its own (docs/PYTHON.md).
#include "bindings.hpp"

#include "safeprio/version.hpp"

PYBIND11_MODULE(_safeprio, m) {
  namespace python = safeprio::python;
  m.doc() = "safeprio: learn safe soft task priorities of multi-task torque controllers (C++ core bindings)";
  m.attr("__version__") = safeprio::kVersion;
  m.def("data_dir", [] {
    const safeprio::engine::DataDir data = python::module_data_dir();
    if (data.dir.empty()) throw std::invalid_argument(data.why);
    return data.dir.string();
  }, "The directory of the bundled robots and scenarios (as `safeprio version` prints it).");
  python::bind_scenario(m);
  python::bind_optimizers(m);
  python::bind_runs(m);
}
