#include "safeprio/control/dynamics_view.hpp"

namespace safeprio::control {

void DynamicsView::resize(int dof, int n_frames, int n_orientations, bool center_of_mass_wanted, int contact_rows) {
  floating_base = contact_rows >= 0;
  const int columns = floating_base ? 6 + dof : dof;
  q = Eigen::VectorXd::Zero(dof);
  qd = Eigen::VectorXd::Zero(dof);
  mass_matrix = Eigen::MatrixXd::Identity(columns, columns);
  bias = Eigen::VectorXd::Zero(columns);
  frames.assign(static_cast<std::size_t>(n_frames), FrameState{});
  for (auto& frame : frames) frame.jacobian = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, columns);
  orientations.assign(static_cast<std::size_t>(n_orientations), OrientationState{});
  for (auto& o : orientations) o.jacobian = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, columns);
  center_of_mass = FrameState{};
  center_of_mass.jacobian = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, center_of_mass_wanted ? columns : 0);
  has_center_of_mass = center_of_mass_wanted;
  contact_jacobian = Eigen::MatrixXd::Zero(floating_base ? contact_rows : 0, floating_base ? columns : 0);
  contact_jdot_nu = Eigen::VectorXd::Zero(floating_base ? contact_rows : 0);
}

}  // namespace safeprio::control
