#include "alexcore/estimation/linear_filter.hpp"
#include "alexcore/interrupt.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "alexcore/model.hpp"

namespace alexcore {

void PiecewiseLinearModel::check(const std::string& who, Eigen::Index n_samples) const {
  const size_t ns = starts.size();
  if (ns == 0 || starts[0] != 0 || Phi.size() != ns || Q.size() != ns || C.size() != ns)
    throw ModelError(who + ": the model needs one Phi, Q and C per segment, the first segment starting at sample 0");
  const Eigen::Index nx = Phi[0].rows(), ny = C[0].rows();
  for (size_t j = 0; j < ns; ++j) {
    if (j > 0 && (starts[j] <= starts[j - 1] || starts[j] >= n_samples))
      throw ModelError(who + ": segment starts must increase within the record (" + std::to_string(n_samples) +
                       " samples)");
    if (Phi[j].rows() != nx || Phi[j].cols() != nx || Q[j].rows() != nx || Q[j].cols() != nx)
      throw ModelError(who + ": Phi and Q must be " + std::to_string(nx) + " x " + std::to_string(nx));
    if (C[j].rows() != ny || C[j].cols() != nx)
      throw ModelError(who + ": C must be " + std::to_string(ny) + " x " + std::to_string(nx));
  }
}

CovarianceRecursion::CovarianceRecursion(const PiecewiseLinearModel& model, const VectorX& R, const MatrixX& P0,
                                         Eigen::Index n_samples)
    : m_(model), R_(R), P_(P0) {
  model.check("linear filter", n_samples);
  const Eigen::Index nx = model.Phi[0].rows(), ny = model.C[0].rows();
  if (P0.rows() != nx || P0.cols() != nx)
    throw ModelError("linear filter: P0 must be " + std::to_string(nx) + " x " + std::to_string(nx));
  if (R.size() != ny || !(R.array() > 0.0).all())
    throw ModelError("linear filter: R must hold one positive variance per output (" + std::to_string(ny) + ")");
}

void CovarianceRecursion::predict() {
  ++k_;
  PhiP_.noalias() = Phi() * P_;
  P_.noalias() = PhiP_ * Phi().transpose();
  P_ += m_.Q[seg_];
  if (seg_ + 1 < static_cast<int>(m_.starts.size()) && k_ == m_.starts[seg_ + 1]) ++seg_;
}
void CovarianceRecursion::update(const std::vector<Eigen::Index>& valid) {
  if (valid.empty()) {
    K_.resize(P_.rows(), 0);
    return;
  }
  const MatrixX Cv = C()(valid, Eigen::all);
  PCt_.noalias() = P_ * Cv.transpose();
  S_.noalias() = Cv * PCt_;
  S_.diagonal() += R_(valid);
  llt_.compute(S_);
  if (llt_.info() != Eigen::Success)
    throw ModelError("linear filter: innovation covariance not positive definite at sample " + std::to_string(k_));
  K_ = llt_.solve(PCt_.transpose()).transpose();  // P C^T S^-1
  // P - K S K^T, kept symmetric (the Joseph form costs twice as much and changed the likelihood
  // of the dev records by less than 1e-13 relative)
  P_.noalias() -= K_ * PCt_.transpose();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
}

LinearFilterPass linear_filter_innovations(const PiecewiseLinearModel& model, const VectorX& R, const MatrixX& Y,
                                           const VectorX& x0, const MatrixX& P0) {
  CovarianceRecursion cov(model, R, P0, Y.rows());
  const Eigen::Index nx = model.Phi[0].rows(), ny = model.C[0].rows(), N = Y.rows();
  if (Y.cols() != ny) throw ModelError("linear filter: Y must have " + std::to_string(ny) + " columns");
  if (x0.size() != nx) throw ModelError("linear filter: x0 must have " + std::to_string(nx) + " entries");

  LinearFilterPass pass;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  pass.innovations = MatrixX::Constant(N, ny, nan);
  pass.innovation_variance = MatrixX::Constant(N, ny, nan);
  VectorX x = x0;
  std::vector<Eigen::Index> valid;
  for (Eigen::Index k = 0; k < N; ++k) {
    check_interrupt();
    if (k > 0) {
      x = cov.Phi() * x;  // the segment of sample k - 1
      cov.predict();
    }
    valid.clear();
    for (Eigen::Index j = 0; j < ny; ++j)
      if (std::isfinite(Y(k, j))) valid.push_back(j);
    cov.update(valid);
    if (valid.empty()) continue;
    const VectorX nu = Y.row(k)(valid).transpose() - cov.C()(valid, Eigen::all) * x;
    x += cov.gain() * nu;
    const Eigen::LLT<MatrixX>& llt = cov.factor();
    pass.neg_log_likelihood += 0.5 * llt.matrixL().solve(nu).squaredNorm() + llt.matrixLLT().diagonal().array().log().sum();
    pass.n_valid += static_cast<int>(valid.size());
    const MatrixX& S = cov.innovation_covariance();
    for (size_t a = 0; a < valid.size(); ++a) {
      pass.innovations(k, valid[a]) = nu[a];
      pass.innovation_variance(k, valid[a]) = S(a, a);
    }
  }
  return pass;
}

}  // namespace alexcore
