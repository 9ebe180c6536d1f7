// Output-error maximum-likelihood estimation: minimise
//   L = 1/2 sum_k e_k^T R^-1 e_k + 1/2 sum_j n_j ln R_jj,   e = y_measured - y_simulated,
// over theta (Levenberg-Marquardt, Ceres) alternately with the diagonal
// measurement-noise covariance R = mean of e^2 per channel. NaN samples are skipped.
#pragma once

#include "alexcore/estimation/estimator.hpp"
#include "alexcore/estimation/output_simulator.hpp"

namespace alexcore {

struct OutputErrorOptions : EstimatorOptions {
  VectorX weights;         // per output channel; 0 = channel not used; empty = all 1
  VectorX R;               // diagonal noise variances: start values, or the fixed R; empty = from residuals
  bool estimate_R = true;  // false: R is fixed (must then be given)
};

struct OutputErrorProblem {
  OutputSimulator* simulator = nullptr;
  MatrixX Y_measured;  // n_samples x n_outputs, NaN = missing
  VectorX theta0;
};

EstimationResult estimate_output_error(OutputSimulator& simulator, const MatrixX& Y_measured,
                                       const VectorX& theta0, const OutputErrorOptions& options,
                                       const ProgressCallback& progress = {});
EstimationResult estimate_output_error(const OutputErrorProblem& problem,
                                       const OutputErrorOptions& options,
                                       const ProgressCallback& progress = {});

}  // namespace alexcore
