// Innovations of a linear time-invariant Kalman filter over a record:
//   x_{k+1} = Phi x_k + w_k, w_k ~ N(0, Q);   y_k = C x_k + v_k, v_k ~ N(0, diag R),
// x_0 ~ N(x0, P0). Time-varying gain (the covariance recursion runs in full), so
// missing samples (NaN) are simply left out: a sample updates with its valid
// channels only, and one without any is a pure prediction. For the diagnosis'
// filter-error judgement of turbulence (python/alexcore/turbulence_filter.py),
// where the filter runs over thousands of samples for every likelihood evaluation.
#pragma once

#include "alexcore/spatial.hpp"

namespace alexcore {

struct LinearFilterPass {
  MatrixX innovations;              // N x ny: y_k - C x_k|k-1, NaN where missing
  MatrixX innovation_variance;      // N x ny: diagonal of S_k = C P_k|k-1 C^T + R, NaN where missing
  double neg_log_likelihood = 0.0;  // 1/2 sum_k (nu_k^T S_k^-1 nu_k + ln det S_k), without the 2 pi term
  int n_valid = 0;                  // valid (sample, channel) entries
};

// Throws ModelError on inconsistent sizes or a non-positive R, and (naming the
// sample) when an innovation covariance is not positive definite.
LinearFilterPass linear_filter_innovations(const MatrixX& Phi, const MatrixX& Q, const MatrixX& C, const VectorX& R,
                                           const MatrixX& Y, const VectorX& x0, const MatrixX& P0);

}  // namespace alexcore
