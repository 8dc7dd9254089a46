#include "safeprio/control/dynamics_view.hpp"

namespace safeprio::control {

void DynamicsView::resize(int dof, int n_frames) {
  q = Eigen::VectorXd::Zero(dof);
  qd = Eigen::VectorXd::Zero(dof);
  mass_matrix = Eigen::MatrixXd::Identity(dof, dof);
  bias = Eigen::VectorXd::Zero(dof);
  frames.assign(static_cast<std::size_t>(n_frames), FrameState{});
  for (auto& frame : frames) frame.jacobian = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, dof);
}

}  // namespace safeprio::control
