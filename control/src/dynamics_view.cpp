#include "safeprio/control/dynamics_view.hpp"

namespace safeprio::control {

void DynamicsView::resize(int dof, int n_frames, int n_orientations, bool center_of_mass_wanted) {
  q = Eigen::VectorXd::Zero(dof);
  qd = Eigen::VectorXd::Zero(dof);
  mass_matrix = Eigen::MatrixXd::Identity(dof, dof);
  bias = Eigen::VectorXd::Zero(dof);
  frames.assign(static_cast<std::size_t>(n_frames), FrameState{});
  for (auto& frame : frames) frame.jacobian = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, dof);
  orientations.assign(static_cast<std::size_t>(n_orientations), OrientationState{});
  for (auto& o : orientations) o.jacobian = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, dof);
  center_of_mass = FrameState{};
  center_of_mass.jacobian = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, center_of_mass_wanted ? dof : 0);
  has_center_of_mass = center_of_mass_wanted;
}

}  // namespace safeprio::control
