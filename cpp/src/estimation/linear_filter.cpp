#include "alexcore/estimation/linear_filter.hpp"
#include "alexcore/interrupt.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "alexcore/model.hpp"

namespace alexcore {

namespace {
void check_model(const MatrixX& Phi, const MatrixX& Q, const MatrixX& C, Eigen::Index nx, Eigen::Index ny) {
  if (Phi.rows() != nx || Phi.cols() != nx || Q.rows() != nx || Q.cols() != nx)
    throw ModelError("linear filter: Phi and Q must be " + std::to_string(nx) + " x " + std::to_string(nx));
  if (C.rows() != ny || C.cols() != nx)
    throw ModelError("linear filter: C must be " + std::to_string(ny) + " x " + std::to_string(nx));
}
}  // namespace

CovarianceRecursion::CovarianceRecursion(const MatrixX& Phi, const MatrixX& Q, const MatrixX& C, const VectorX& R,
                                         const MatrixX& P0)
    : Phi_(&Phi), Q_(&Q), C_(&C), R_(R), P_(P0) {
  const Eigen::Index nx = Phi.rows(), ny = C.rows();
  check_model(Phi, Q, C, nx, ny);
  if (P0.rows() != nx || P0.cols() != nx)
    throw ModelError("linear filter: P0 must be " + std::to_string(nx) + " x " + std::to_string(nx));
  if (R.size() != ny || !(R.array() > 0.0).all())
    throw ModelError("linear filter: R must hold one positive variance per output (" + std::to_string(ny) + ")");
}

void CovarianceRecursion::set_model(const MatrixX& Phi, const MatrixX& Q, const MatrixX& C) {
  check_model(Phi, Q, C, P_.rows(), R_.size());
  Phi_ = &Phi;
  Q_ = &Q;
  C_ = &C;
}

void CovarianceRecursion::predict() {
  ++k_;
  PhiP_.noalias() = *Phi_ * P_;
  P_.noalias() = PhiP_ * Phi_->transpose();
  P_ += *Q_;
}

void CovarianceRecursion::update(const std::vector<Eigen::Index>& valid) {
  if (valid.empty()) {
    K_.resize(P_.rows(), 0);
    return;
  }
  const MatrixX Cv = (*C_)(valid, Eigen::all);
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

LinearFilterPass linear_filter_innovations(const MatrixX& Phi, const MatrixX& Q, const MatrixX& C, const VectorX& R,
                                           const MatrixX& Y, const VectorX& x0, const MatrixX& P0) {
  CovarianceRecursion cov(Phi, Q, C, R, P0);
  const Eigen::Index nx = Phi.rows(), ny = C.rows(), N = Y.rows();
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
      x = Phi * x;
      cov.predict();
    }
    valid.clear();
    for (Eigen::Index j = 0; j < ny; ++j)
      if (std::isfinite(Y(k, j))) valid.push_back(j);
    cov.update(valid);
    if (valid.empty()) continue;
    const VectorX nu = Y.row(k)(valid).transpose() - C(valid, Eigen::all) * x;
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
