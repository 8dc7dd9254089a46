// `safeprio model URDF`: loads a robot description and prints what safeprio
// makes of it (merged bodies, masses, limits, hulls) and its dynamics at one
// configuration, so that anyone can cross-check them against another tool.
#include "command.hpp"
#include "safeprio/engine/model/model_report.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"

#include <cmath>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace safeprio::cli {
namespace {

struct ModelOptions {
  std::string urdf;
  std::vector<std::string> packages;
  std::vector<std::string> joints;
  std::string q;
  std::string qd;
  bool json = false;
  std::string inertia = "strict";
  bool check = false;
};

// A comma-separated list of `dof` finite numbers (empty text: zeros).
Eigen::VectorXd parse_vector(const std::string& option, const std::string& text, int dof) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(dof);
  if (text.empty()) return out;
  std::vector<std::string> items;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, ',');) items.push_back(item);
  if (static_cast<int>(items.size()) != dof) {
    throw std::invalid_argument(option + ": " + std::to_string(items.size()) + " values given, the model has " +
                                std::to_string(dof) + " joints");
  }
  for (int i = 0; i < dof; ++i) {
    const std::string& item = items[static_cast<std::size_t>(i)];
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(value)) {
      throw std::invalid_argument(option + ": value " + std::to_string(i + 1) + " ('" + item +
                                  "') is not a finite number");
    }
    out[i] = value;
  }
  return out;
}

RunFunction setup_model(CLI::App& sub) {
  auto options = std::make_shared<ModelOptions>();
  sub.add_option("urdf", options->urdf, "URDF file")->required();
  sub.add_option("--package", options->packages, "Resolve package://NAME/ to DIR (NAME=DIR, repeatable)");
  sub.add_option("--joints", options->joints, "Actuated joints in this order (comma-separated; others locked at 0)")
      ->delimiter(',');
  sub.add_option("--q", options->q, "Joint positions, comma-separated (rad or m; default 0)");
  sub.add_option("--qd", options->qd, "Joint velocities, comma-separated (default 0)");
  sub.add_option("--inertia", options->inertia,
                 "Non-physical inertia of a simulated (merged) body: strict (refuse), repair (make it physical), "
                 "warn (keep it)")
      ->check(CLI::IsMember({"strict", "repair", "warn"}));
  sub.add_flag("--check", options->check,
               "Also print what was merged, repaired or ignored, and each joint origin's distance to its parent "
               "link's collision shapes");
  sub.add_flag("--json", options->json, "Print JSON: dof, joint_names, M, bias, links [{name, position, jacobian}]");
  return [options] {
    engine::LoadOptions load;
    load.actuated_joints = options->joints;
    for (const auto& package : options->packages) load.packages.insert(engine::parse_package_option(package));
    load.inertia = engine::parse_inertia_policy(options->inertia);
    load.check = options->check;
    const engine::RobotModel model = engine::load_urdf(options->urdf, load);
    const Eigen::VectorXd q = parse_vector("--q", options->q, model.dof());
    const Eigen::VectorXd qd = parse_vector("--qd", options->qd, model.dof());
    const Eigen::Vector3d gravity(0.0, 0.0, -9.81);
    if (options->json) {
      std::cout << engine::model_report_json(model, q, qd, gravity).dump(2) << '\n';
    } else {
      engine::print_model_report(std::cout, model, q, qd, gravity);
      if (options->check) {
        std::cout << "check:\n";
        engine::print_load_check(std::cout, model);
      }
    }
    return int{kSuccess};
  };
}

const CommandRegistrar registrar{{"model", "Load a URDF and print its model and dynamics at a configuration",
                                  setup_model}};

}  // namespace
}  // namespace safeprio::cli
