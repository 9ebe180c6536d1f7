// Cramer-Rao bounds from the whitened residual Jacobian, their correction for
// coloured residuals, and residual statistics per channel (RMS, Theil
// inequality coefficient, whiteness).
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
  VectorX singular_values;  // of the column-normalised whitened Jacobian, largest first
  // Its right singular vectors (columns, same order): the parameter directions
  // in normalised units; the last ones are the least identifiable.
  MatrixX directions;
  // sqrt of the normalised covariance's diagonal: how many times a parameter's
  // std exceeds the one it would have if it alone were estimated.
  VectorX inflation;
  // Corrected for coloured residuals (colored_information); empty when the
  // estimator has no such correction (then std is the one to use).
  VectorX corrected_std;
  MatrixX corrected_covariance;
  int rank = 0;
  bool rank_deficient = false;
  std::vector<int> unidentifiable;  // parameters with a share in the null space
  std::vector<CorrelatedPair> highly_correlated;
};

// J: whitened residual Jacobian (Fisher information = J^T J). Uses the SVD of
// the column-normalised J so that the rank test does not depend on units.
CramerRao cramer_rao(const MatrixX& J, double rank_tolerance, double correlation_threshold);

// The middle of the sandwich covariance M^-1 B M^-1 of an estimate whose
// residuals are coloured (Morelli & Klein, "Aircraft System Identification",
// the corrected Cramer-Rao bounds of SIDPAC's m_colores):
//   B = sum_k sum_l G_k^T Rvv(l - k) G_l  within each record,
// G_k (channels x parameters) the sensitivities of sample k weighted by R^-1,
// Rvv(m) = diag_a of the unbiased estimate of E[e_a(k) e_a(k + m)]: diagonal, as
// the likelihood's R (SIDPAC keeps the cross-correlations, whose nc^2 spectra
// dominate the cost with many channels; docs/estimation.md).
// With white residuals of variance R, B = M (the plain bounds).
// G: one matrix per channel, samples x parameters, zero where the sample is missing;
// E: samples x channels, NaN = missing; record_starts: first row of every record
// after the first (no correlation across records). max_lag: 0 = all lags,
// unweighted, as SIDPAC; > 0 = lags up to it with Bartlett weights
// 1 - |m|/(max_lag + 1); < 0 = the same up to twice the longest lag at which a
// channel's autocorrelation falls below 5 %, at most a tenth of the record.
// All lags are exact for the sum but degenerate at the optimum: a parameter
// with a constant sensitivity (a bias) zeroes its residual's sum, and with it
// its B. Evaluated by FFT, O(N log N) per record.
MatrixX colored_information(const std::vector<MatrixX>& G, const MatrixX& E,
                            const std::vector<int>& record_starts, int max_lag);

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
