// Filter-error maximum-likelihood estimation for state-space models with
// process noise: dx/dt = f(x, u, p) + F w, y = h(x, u, p) + v, w, v white,
// F = diag(process-noise std), R = diag(measurement-noise variance).
// An extended Kalman filter (time-varying gain; the state predicted by the same
// RK4 integrator, the covariance by the system linearised numerically about the
// current estimate) gives innovations nu_k with covariance S_k; Levenberg-
// Marquardt minimises the exact negative log-likelihood
//   L = 1/2 sum_k (nu_k^T S_k^-1 nu_k + ln det S_k)
// over theta = [p(free), F(noisy states), ln R_jj] at once (the ln det S_k
// terms enter as residuals sqrt(ln det S_k - sum ln R_min)). Estimating R
// jointly rather than by relaxation avoids the slow fixed-point iteration of
// R when the measurement noise is small against the process noise.
#pragma once

#include "alexcore/estimation/estimator.hpp"
#include "alexcore/estimation/state_space.hpp"

namespace alexcore {

struct FilterErrorOptions : EstimatorOptions {
  VectorX R;                             // start (or fixed) measurement-noise variances; empty = from OE residuals at start
  bool estimate_R = true;
  std::vector<int> process_noise_states; // states with process noise; empty = all
  VectorX process_noise;                 // start std per noisy state; empty = heuristic from the simulated states
  IntegrationOptions integration;
};

// theta0 = p(free_parameters) start values (the others are taken from p).
// The result's theta is [p(free), F(noisy states)], std and correlation likewise; R is result.R.
EstimationResult estimate_filter_error(std::shared_ptr<StateSpaceSystem> system,
                                       const StateSpaceRecord& record, const MatrixX& Y_measured,
                                       const VectorX& p, const VectorX& x0,
                                       const std::vector<int>& free_parameters,
                                       const FilterErrorOptions& options,
                                       const ProgressCallback& progress = {});
// The same for a system the caller owns (it must outlive the call).
EstimationResult estimate_filter_error(StateSpaceSystem& system, const StateSpaceRecord& record,
                                       const MatrixX& Y_measured, const VectorX& p, const VectorX& x0,
                                       const std::vector<int>& free_parameters, const FilterErrorOptions& options,
                                       const ProgressCallback& progress = {});

}  // namespace alexcore
