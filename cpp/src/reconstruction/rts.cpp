#include "alexcore/reconstruction/rts.hpp"
#include "alexcore/interrupt.hpp"

#include <string>

#include <Eigen/Cholesky>

#include "alexcore/model.hpp"

namespace alexcore {

SmoothedTrajectory rts_smooth(const FilterPass& pass) {
  const int n = static_cast<int>(pass.filtered.size());
  SmoothedTrajectory s;
  s.state.resize(n);
  s.cov.resize(n);
  if (n == 0) return s;
  s.state[n - 1] = pass.filtered[n - 1];
  s.cov[n - 1] = pass.filtered_cov[n - 1];
  for (int k = n - 2; k >= 0; --k) {
    check_interrupt();
    // Gain C = P_f F^T P_p^-1, from the symmetric solve P_p C^T = F P_f.
    const Eigen::LLT<MatrixX> predicted(pass.predicted_cov[k + 1]);
    if (predicted.info() != Eigen::Success)
      throw SimulationError("flight-path smoother: predicted covariance at sample " + std::to_string(k + 1) +
                            " is not positive definite");
    const MatrixX C = predicted.solve(apply_transition(pass.transition[k + 1], pass.filtered_cov[k])).transpose();
    const VectorX correction = C * boxminus(pass.layout, s.state[k + 1], pass.predicted[k + 1]);
    s.state[k] = boxplus(pass.layout, pass.filtered[k], correction);
    s.cov[k] = pass.filtered_cov[k] + C * (s.cov[k + 1] - pass.predicted_cov[k + 1]) * C.transpose();
    s.cov[k] = 0.5 * (s.cov[k] + s.cov[k].transpose()).eval();
  }
  return s;
}

}  // namespace alexcore
