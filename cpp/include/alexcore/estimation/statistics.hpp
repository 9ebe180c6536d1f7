// Cramer-Rao bounds from the whitened residual Jacobian, and residual
// statistics per channel (RMS, Theil inequality coefficient, whiteness).
#pragma once

#include <vector>

#include "alexcore/spatial.hpp"

namespace alexcore {

struct CorrelatedPair {
  int i = 0, j = 0;
  double r = 0.0;
};

struct CramerRao {
  VectorX std;              // +inf for parameters in the unidentifiable subspace
  MatrixX covariance;       // pseudo-inverse of the Fisher information
  MatrixX correlation;
  VectorX singular_values;  // of the column-normalised whitened Jacobian
  int rank = 0;
  bool rank_deficient = false;
  std::vector<int> unidentifiable;  // parameters with a share in the null space
  std::vector<CorrelatedPair> highly_correlated;
};

// J: whitened residual Jacobian (Fisher information = J^T J). Uses the SVD of
// the column-normalised J so that the rank test does not depend on units.
CramerRao cramer_rao(const MatrixX& J, double rank_tolerance, double correlation_threshold);

struct ChannelStatistics {
  int n = 0;                // valid samples
  double mean = 0.0, rms = 0.0;
  double theil = 0.0;       // sqrt(mean e^2) / (sqrt(mean y^2) + sqrt(mean y_model^2)), 0..1
  VectorX autocorrelation;  // normalised, lags 1..max_lag, pairs with both samples valid
  double ljung_box = 0.0;   // Q = n(n+2) sum r_k^2/(n-k)
  int ljung_box_dof = 0;
  double ljung_box_p = 1.0; // chi^2 survival: small = not white
  double outside_band = 0.0;// fraction of |r_k| > 1.96/sqrt(n)
};

// residual, measured, model: one channel (NaN = missing, skipped).
ChannelStatistics channel_statistics(const VectorX& residual, const VectorX& measured,
                                     const VectorX& model, int max_lag);

// Survival function of the chi-square distribution.
double chi_square_sf(double x, int dof);

}  // namespace alexcore
