// The weighted residual vector r(theta) that the Gauss-Newton / Levenberg-
// Marquardt machinery minimises (1/2 |r|^2), with the noise-covariance
// relaxation hooks shared by the output-error and filter-error methods.
#pragma once

#include <memory>
#include <vector>

#include "alexcore/spatial.hpp"

namespace alexcore {

class ResidualModel {
 public:
  virtual ~ResidualModel() = default;
  virtual int n_parameters() const = 0;
  virtual int n_residuals() const = 0;
  // The first n_information_residuals() rows are whitened measurement residuals
  // (their Jacobian gives the Fisher information); later rows are penalty terms.
  virtual int n_information_residuals() const { return n_residuals(); }
  // Likewise the first n_information_parameters() entries of theta are the
  // reported parameters; later ones (noise parameters) are nuisance.
  virtual int n_information_parameters() const { return n_parameters(); }
  // false when the trial cannot be evaluated (e.g. the simulation diverges).
  virtual bool residuals(const VectorX& theta, VectorX& r) = 0;
  // Analytic Jacobian dr/dtheta if available; false = use finite differences.
  virtual bool jacobian(const VectorX& theta, VectorX& r, MatrixX& J) {
    (void)theta; (void)r; (void)J;
    return false;
  }
  // An independent copy for parallel finite differences; nullptr = serial.
  virtual std::unique_ptr<ResidualModel> clone() const { return nullptr; }
};

// A residual model whose weights come from noise covariances estimated
// alternately with theta (relaxation).
class LikelihoodModel : public ResidualModel {
 public:
  // Re-estimates the noise covariances at theta; false when they are fixed
  // (then one Levenberg-Marquardt run is the whole fit).
  virtual bool update_noise(const VectorX& theta) = 0;
  // Negative log-likelihood (without the 2*pi constant) = 1/2 |r|^2 + offset.
  virtual double cost_offset() const = 0;
  // B of colored_information (statistics.hpp) from the information rows of the
  // residuals r and their Jacobian J at one theta; false when the model's
  // residuals are white by construction (filter error's innovations).
  virtual bool colored_information(const VectorX& r, const MatrixX& J, const std::vector<int>& record_starts,
                                   int max_lag, MatrixX& B) const {
    (void)r; (void)J; (void)record_starts; (void)max_lag; (void)B;
    return false;
  }
};

}  // namespace alexcore
