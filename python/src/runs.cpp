// safeprio.read_run, safeprio.report and safeprio.Model.
#include "bindings.hpp"

#include "safeprio/engine/model/model_report.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"
#include "safeprio/reports/report.hpp"
#include "safeprio/reports/run_data.hpp"

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace safeprio::python {
namespace {

py::object table_dict(const std::optional<reports::CsvTable>& table) {
  if (!table) return py::none();
  py::dict d;
  for (const auto& name : table->header()) d[py::str(name)] = to_array(table->column(name));
  return d;
}

std::string file_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

py::dict read_run(const std::string& dir) {
  if (!std::filesystem::is_directory(dir)) throw std::invalid_argument(dir + ": not a directory");
  reports::RunData run;
  {
    py::gil_scoped_release release;
    run = reports::load_run(dir);
  }
  py::dict d;
  d["dir"] = dir;
  d["result"] = py::none();
  if (run.result) d["result"] = to_python(nlohmann::json::parse(file_text(run.dir / "result.json")));
  d["log"] = table_dict(run.log);
  d["rollout"] = table_dict(run.rollout);
  d["robust_rollouts"] = table_dict(run.robust);
  d["config"] = run.scenario ? py::object(py::str(file_text(run.dir / "config.yaml"))) : py::object(py::none());
  py::dict errors;
  const std::pair<const char*, const std::string*> parts[] = {{"result", &run.result_error},
                                                              {"log", &run.log_error},
                                                              {"rollout", &run.rollout_error},
                                                              {"config", &run.scenario_error},
                                                              {"robust_rollouts", &run.robust_error}};
  for (const auto& [name, error] : parts)
    if (!error->empty()) errors[name] = *error;
  d["errors"] = errors;
  return d;
}

std::vector<std::string> report(const std::string& dir, const std::map<std::string, std::string>& packages) {
  if (!std::filesystem::is_directory(dir)) throw std::invalid_argument(dir + ": not a directory");
  reports::ReportOptions options;
  for (const auto& [name, path] : packages) options.packages[name] = path;
  std::vector<std::filesystem::path> files;
  {
    py::gil_scoped_release release;
    files = reports::write_report(dir, options);
  }
  std::vector<std::string> out;
  for (const auto& f : files) out.push_back(f.string());
  return out;
}

struct ModelHandle {
  std::shared_ptr<const engine::RobotModel> model;

  Eigen::VectorXd state(const py::object& x, const std::string& name) const {
    if (x.is_none()) return Eigen::VectorXd::Zero(model->dof());
    const Eigen::VectorXd v = vector_of(x.cast<Array>(), name);
    if (v.size() != model->dof())
      throw std::invalid_argument(name + ": " + std::to_string(v.size()) + " values given, the model has " +
                                  std::to_string(model->dof()) + " joints");
    for (Eigen::Index i = 0; i < v.size(); ++i)
      if (!std::isfinite(v(i)))
        throw std::invalid_argument(name + ": value " + std::to_string(i + 1) + " is not a finite number");
    return v;
  }

  /// `safeprio model --json` at (q, q̇).
  nlohmann::json report(const py::object& q, const py::object& qd, const Array& gravity) const {
    const Eigen::VectorXd g = vector_of(gravity, "gravity");
    if (g.size() != 3) throw std::invalid_argument("gravity: expected 3 values");
    return engine::model_report_json(*model, state(q, "q"), state(qd, "qd"), g);
  }
};

py::object float_array(const nlohmann::json& j) {
  return py::module_::import("numpy").attr("array")(to_python(j), py::arg("dtype") = "float64");
}

const nlohmann::json& link_of(const nlohmann::json& report, const std::string& name) {
  for (const auto& link : report["links"])
    if (link["name"] == name) return link;
  std::string known;
  for (const auto& link : report["links"]) known += (known.empty() ? "" : ", ") + link["name"].get<std::string>();
  throw py::key_error("no link '" + name + "' in the model (links: " + known + ")");
}

ModelHandle load_model(const std::string& urdf, const std::map<std::string, std::string>& packages,
                       const std::vector<std::string>& joints, const std::string& inertia) {
  engine::LoadOptions load;
  load.actuated_joints = joints;
  for (const auto& [name, dir] : packages) load.packages[name] = dir;
  load.inertia = engine::parse_inertia_policy(inertia);
  py::gil_scoped_release release;
  return {std::make_shared<const engine::RobotModel>(engine::load_urdf(urdf, load))};
}

}  // namespace

void bind_runs(py::module_& m) {
  m.def("read_run", &read_run, py::arg("dir"), R"doc(
The files of a run directory (``safeprio optimize``), read as ``safeprio
report`` reads them: a dict with result (result.json as a dict), log
(log.csv), rollout (best_rollout.csv) and robust_rollouts (robust runs) as
dicts of column name → numpy array, config (config.yaml's text), and errors
(why a part is None, per file).
)doc");
  m.def("report", &report, py::arg("dir"), py::arg("packages") = std::map<std::string, std::string>{}, R"doc(
``safeprio report DIR``: (re)generates the figures and report.md/report.html
of a run or benchmark directory; returns the files written. packages:
package name → directory for the robot's meshes (--package NAME=DIR).
)doc");

  py::class_<ModelHandle>(m, "Model", R"doc(
A robot description (URDF) loaded as ``safeprio model`` loads it, with its
rigid-body dynamics: M(q), the bias forces f(q, q̇), and every link origin's
position and position Jacobian. packages: package name → directory for
``package://`` URIs; joints: the actuated joints in this order (others
locked at 0); inertia: 'strict', 'repair' or 'warn'.
)doc")
      .def(py::init(&load_model), py::arg("urdf"), py::arg("packages") = std::map<std::string, std::string>{},
           py::arg("joints") = std::vector<std::string>{}, py::arg("inertia") = "strict")
      .def_property_readonly("dof", [](const ModelHandle& h) { return h.model->dof(); })
      .def_property_readonly("name", [](const ModelHandle& h) { return h.model->name(); })
      .def_property_readonly("joint_names", [](const ModelHandle& h) { return h.model->joint_names(); })
      .def_property_readonly("total_mass", [](const ModelHandle& h) { return h.model->total_mass_kg(); }, "kg")
      .def(
          "summary",
          [](const ModelHandle& h, const py::object& q, const py::object& qd, const Array& gravity) {
            return to_python(h.report(q, qd, gravity));
          },
          py::arg("q") = py::none(), py::arg("qd") = py::none(), py::arg("gravity") = std::vector<double>{0, 0, -9.81},
          "``safeprio model --json`` as a dict (summary, M, bias, links).")
      .def(
          "M",
          [](const ModelHandle& h, const py::object& q) {
            return float_array(h.report(q, py::none(), to_array(std::vector<double>{0, 0, -9.81}))["M"]);
          },
          py::arg("q") = py::none(), "The joint-space mass matrix M(q), shape (dof, dof).")
      .def(
          "bias",
          [](const ModelHandle& h, const py::object& q, const py::object& qd, const Array& gravity) {
            return float_array(h.report(q, qd, gravity)["bias"]);
          },
          py::arg("q") = py::none(), py::arg("qd") = py::none(), py::arg("gravity") = std::vector<double>{0, 0, -9.81},
          "The bias forces f(q, q̇) (gravity, Coriolis, centrifugal; N m), shape (dof,).")
      .def(
          "frame_positions",
          [](const ModelHandle& h, const py::object& q) {
            const nlohmann::json r = h.report(q, py::none(), to_array(std::vector<double>{0, 0, -9.81}));
            py::dict d;
            for (const auto& link : r["links"]) d[py::str(link["name"].get<std::string>())] = float_array(link["position"]);
            return d;
          },
          py::arg("q") = py::none(), "Every link origin's world position (m) at q: name → shape (3,).")
      .def(
          "frame_position",
          [](const ModelHandle& h, const std::string& link, const py::object& q) {
            return float_array(link_of(h.report(q, py::none(), to_array(std::vector<double>{0, 0, -9.81})), link)["position"]);
          },
          py::arg("link"), py::arg("q") = py::none(), "One link origin's world position (m) at q, shape (3,).")
      .def(
          "jacobian",
          [](const ModelHandle& h, const std::string& link, const py::object& q) {
            return float_array(link_of(h.report(q, py::none(), to_array(std::vector<double>{0, 0, -9.81})), link)["jacobian"]);
          },
          py::arg("link"), py::arg("q") = py::none(), "A link origin's position Jacobian at q, shape (3, dof).");
}

}  // namespace safeprio::python
