// URDF → RobotModel: urdfdom for the XML, assimp for the meshes.
//
// Everything a user file can get wrong is checked here and reported as a
// ModelError whose message names the file, the element (link, joint, mesh
// URI, package) and what was expected.
#pragma once

#include "safeprio/engine/model/mesh.hpp"
#include "safeprio/engine/model/robot_model.hpp"

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace safeprio::engine {

/// Bad robot description (file, element, expectation in the message).
class ModelError : public std::invalid_argument {
 public:
  explicit ModelError(const std::string& what, std::string option = {}, bool missing = false)
      : std::invalid_argument(what), option_(std::move(option)), missing_(missing) {}
  /// The LoadOptions entry at fault ("actuated_joints[2]",
  /// "locked_joints.NAME"), empty when the fault is in the file.
  const std::string& option() const { return option_; }
  /// The description names a file this machine does not have (the URDF, a
  /// mesh, or a package not found), rather than a file that is wrong.
  bool missing() const { return missing_; }

 private:
  std::string option_;
  bool missing_ = false;
};

/// What to do with an inertia tensor that is not physical (not positive
/// semi-definite or violating the triangle inequality I1 + I2 >= I3). Tensors
/// are judged on the merged body that is simulated, not link by link.
enum class InertiaPolicy {
  kStrict,  ///< refuse the file (the default)
  kRepair,  ///< raise the principal moments just enough, with a note naming the body and the change
  kWarn,    ///< simulate the tensor as given, with a note
};

/// "strict", "repair", "warn" ↔ InertiaPolicy; parse throws std::invalid_argument.
InertiaPolicy parse_inertia_policy(const std::string& text);
const char* inertia_policy_name(InertiaPolicy policy);

struct LoadOptions {
  /// Joints to simulate, in this order (it becomes the joint order). Empty:
  /// every revolute, continuous and prismatic joint in depth-first URDF order,
  /// except mimic joints, which are locked at offset + multiplier × (their
  /// leader's locked position, 0 when the leader is actuated): safeprio
  /// simulates no joint coupling (docs/ROBOTS.md).
  std::vector<std::string> actuated_joints;
  /// Positions of the movable joints that are not actuated (default 0).
  std::map<std::string, double> locked_positions;
  /// `package://NAME/...` → DIR/... ; searched before the environment.
  std::map<std::string, std::string> packages;
  /// Also search SAFEPRIO_PACKAGE_PATH (':'-separated entries `NAME=DIR` or
  /// `DIR`), ROS_PACKAGE_PATH (`DIR` entries; package NAME is DIR itself
  /// when its last component is NAME, else DIR/NAME) and AMENT_PREFIX_PATH
  /// (`PREFIX` entries; package NAME is PREFIX/share/NAME).
  bool use_environment = true;
  /// Load collision geometry (meshes through assimp). Off: dynamics only.
  bool load_collision = true;
  HullOptions hull;
  InertiaPolicy inertia = InertiaPolicy::kStrict;
  /// Measure every joint origin's distance to its parent link's collision
  /// shapes into RobotModel::load_report().clearances.
  bool check = false;
};

/// Loads a URDF file; relative mesh paths resolve against its folder.
RobotModel load_urdf(const std::string& path, const LoadOptions& options = {});

/// Same from a string; `label` names the source in messages and `base_dir`
/// resolves relative mesh paths.
RobotModel load_urdf_string(const std::string& xml, const std::string& label,
                            const std::string& base_dir, const LoadOptions& options = {});

/// Resolves a mesh URI (`package://`, `file://` or a path) to a file path,
/// percent-decoding URIs; throws ModelError naming `context` and the URI when
/// a package is unknown, the package name is empty or an escape is malformed.
std::string resolve_mesh_uri(const std::string& uri, const std::string& base_dir,
                             const LoadOptions& options, const std::string& context);

/// Parses "NAME=DIR" (the --package option); throws std::invalid_argument.
std::pair<std::string, std::string> parse_package_option(const std::string& text);

}  // namespace safeprio::engine
