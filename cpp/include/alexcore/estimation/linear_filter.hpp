// Innovations of a linear Kalman filter over a record, its model piecewise in time:
//   x_{k+1} = Phi_j x_k + w_k, w_k ~ N(0, Q_j);   y_k = C_j x_k + v_k, v_k ~ N(0, diag R),
// x_0 ~ N(x0, P0), segment j holding from sample starts[j] on. Time-varying gain (the covariance recursion runs in full), so
// missing samples (NaN) are simply left out: a sample updates with its valid
// channels only, and one without any is a pure prediction. For the diagnosis'
// filter-error judgement of turbulence (python/alexcore/diagnosis/turbulence.py),
// where the filter runs over thousands of samples for every likelihood evaluation.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "alexcore/spatial.hpp"

namespace alexcore {

// A linear model over one sample, piecewise in time: segment j holds from sample
// starts[j] on (starts[0] = 0). One segment is a time-invariant model.
struct PiecewiseLinearModel {
  std::vector<int> starts;
  std::vector<MatrixX> Phi, Q, C;
  // Throws ModelError, prefixed by `who`, unless there is one square Phi and Q and
  // one C of as many columns per segment, the starts increasing from 0 below n_samples.
  void check(const std::string& who, Eigen::Index n_samples) const;
};

// The filter's covariance recursion alone, one sample at a time. Gains and
// innovation covariances depend only on the model and on which channels each
// sample holds, not on the data: the linear filter below runs it beside its
// state, the DAE filter (flight_filter_simulator.hpp) once per record.
class CovarianceRecursion {
 public:
  // Throws ModelError on inconsistent sizes (PiecewiseLinearModel::check over
  // n_samples) or a non-positive R. The model and R are referenced, not copied:
  // they must outlive the recursion.
  CovarianceRecursion(const PiecewiseLinearModel& model, const VectorX& R, const MatrixX& P0, Eigen::Index n_samples);
  // One sample on, P <- Phi P Phi^T + Q with the segment of the sample left;
  // then the segment of the new sample holds.
  void predict();
  // The segment of the current sample and its matrices.
  int segment() const { return seg_; }
  const MatrixX& Phi() const { return m_.Phi[seg_]; }
  const MatrixX& C() const { return m_.C[seg_]; }
  // The sample's update with its channels `valid`. Afterwards gain() is
  // P C_v^T S^-1 (nx x |valid|), innovation_covariance() S and factor() its
  // Cholesky factor; with no valid channel nothing changes. Throws ModelError
  // naming the sample (the number of predictions so far) when S is not positive definite.
  void update(const std::vector<Eigen::Index>& valid);
  const MatrixX& gain() const { return K_; }
  const MatrixX& innovation_covariance() const { return S_; }
  const Eigen::LLT<MatrixX>& factor() const { return llt_; }

 private:
  const PiecewiseLinearModel& m_;
  const VectorX& R_;
  int seg_ = 0;
  MatrixX P_, PhiP_, PCt_, S_, K_;
  Eigen::LLT<MatrixX> llt_;
  Eigen::Index k_ = 0;
};

struct LinearFilterPass {
  MatrixX innovations;              // N x ny: y_k - C x_k|k-1, NaN where missing
  MatrixX innovation_variance;      // N x ny: diagonal of S_k = C P_k|k-1 C^T + R, NaN where missing
  double neg_log_likelihood = 0.0;  // 1/2 sum_k (nu_k^T S_k^-1 nu_k + ln det S_k), without the 2 pi term
  int n_valid = 0;                  // valid (sample, channel) entries
};

// Throws ModelError on inconsistent sizes or a non-positive R, and (naming the
// sample) when an innovation covariance is not positive definite.
LinearFilterPass linear_filter_innovations(const PiecewiseLinearModel& model, const VectorX& R, const MatrixX& Y,
                                           const VectorX& x0, const MatrixX& P0);

}  // namespace alexcore
