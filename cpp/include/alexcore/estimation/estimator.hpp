// Options and results common to the output-error and filter-error
// maximum-likelihood estimators, and the relaxation driver they share:
// Levenberg-Marquardt (Ceres) on theta with the noise covariances fixed,
// then a noise-covariance update, until the negative log-likelihood settles.
#pragma once

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "alexcore/estimation/residual_model.hpp"
#include "alexcore/estimation/statistics.hpp"

namespace alexcore {

enum class FiniteDifference { Forward, Central };

struct EstimatorOptions {
  int max_outer_iterations = 25;  // noise-covariance updates
  int max_iterations = 10;        // Levenberg-Marquardt iterations between two updates
  // Levenberg-Marquardt iterations of the whole fit, rejected trial steps included, over all
  // its runs (a run also restarts when a parameter settles on a bound); 0: no budget but
  // the two above.
  int max_total_iterations = 0;
  double tolerance = 1e-6;        // relative change of the negative log-likelihood
  // Also converged when the Gauss-Newton decrement (the decrease of the
  // negative log-likelihood that the full Gauss-Newton step predicts) falls
  // below this, in likelihood units; 0: off. For models whose cost carries
  // simulation noise above tolerance * |L| (the flight fits). With it on, a
  // run also ends when a parameter reaches a bound that the gradient pushes
  // it against, so that the next run holds it.
  double decrement_tolerance = 0.0;
  // And at a rejected step when the current point's decrement is below this: near the
  // optimum a simulated cost's own noise rejects the steps, not LM's model. 0: off.
  double rejected_step_decrement = 0.0;
  // A trial point is evaluated together with the model's sensitivities (one
  // sensitivity run, not a simulation now and a sensitivity run again once
  // the step is accepted) while the current point's Gauss-Newton decrement
  // exceeds this: far from the optimum LM's steps are nearly always accepted.
  // 0: off. The start point always is (its Jacobian is always needed).
  double speculation_decrement = 0.0;
  VectorX lower, upper;           // bounds on theta; empty = unbounded
  std::vector<std::string> parameter_names;  // for messages and warnings; optional
  std::vector<std::string> output_names;     // likewise, per output channel
  VectorX sample_times;                      // likewise, per measurement row [s]
  FiniteDifference finite_difference = FiniteDifference::Forward;
  double fd_step = 0.0;           // relative step; 0 = 1e-6 (forward) or 1e-4 (central)
  VectorX parameter_scale;        // typical magnitudes (step floor); empty = |theta0|, at least 1e-3
  int n_threads = 2;              // finite differences in parallel over clones
  bool use_sensitivities = true;  // ask the model for its own Jacobian first
  double rank_tolerance = 1e-8;   // singular values of the column-normalised Jacobian
  double correlation_threshold = 0.9;
  int max_lag = 20;               // autocorrelation lags for the whiteness statistics
  // First measurement row of every record after the first, for the corrected
  // bounds: residuals of two records are not correlated. Empty: one record.
  std::vector<int> record_starts;
  int bound_max_lag = -1;         // residual-correlation lags in the corrected bounds (colored_information)
};

struct IterationInfo {
  int outer = 0;       // noise-covariance update count
  int iteration = 0;   // Levenberg-Marquardt iteration, counted over the whole fit
  double cost = 0.0;   // negative log-likelihood at the current noise covariances
  double step_norm = 0.0;
  bool step_accepted = true;
  double decrement = NAN;  // Gauss-Newton decrement when decrement_tolerance or speculation is on (after accepted steps)
  VectorX theta;
};
using ProgressCallback = std::function<void(const IterationInfo&)>;

struct EstimationResult {
  VectorX theta, theta0;
  CramerRao cramer_rao;  // std, covariance, correlation, rank, highly correlated pairs
  MatrixX R;             // measurement-noise covariance (diagonal)
  VectorX process_noise; // filter error: process-noise std per state (diagonal F); else empty
  MatrixX residuals;     // measured - simulated (output error) or innovations (filter error); NaN = skipped
  MatrixX Y_model;       // simulated (OE) or predicted (FE) outputs
  std::vector<ChannelStatistics> channels;
  double cost = 0.0, cost_initial = 0.0;  // negative log-likelihood
  bool converged = false;
  int iterations = 0, outer_iterations = 0;
  std::string message;
  std::vector<std::string> warnings;
  std::vector<IterationInfo> history;
};

// Fills theta, cost, history, cramer_rao, convergence and warnings; the caller
// adds the model-specific parts (R, residuals, channels).
EstimationResult estimate_by_relaxation(LikelihoodModel& model, const VectorX& theta0,
                                        const EstimatorOptions& options,
                                        const ProgressCallback& progress);

// Finite-difference Jacobian of r(theta), in parallel over clones of the model;
// steps respect the bounds (a step that would cross one, or that fails, is taken
// the other way). Returns false if the residuals cannot be evaluated.
bool residual_jacobian(ResidualModel& model, std::vector<std::unique_ptr<ResidualModel>>& clones,
                       const VectorX& theta, const VectorX& r0, const EstimatorOptions& options,
                       const VectorX& scale, MatrixX& J);

}  // namespace alexcore
