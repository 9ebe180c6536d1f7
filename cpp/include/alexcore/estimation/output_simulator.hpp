// What the output-error estimator sees of a model: the simulated outputs for a
// parameter vector. The ALEX simulator, the state-space integrator and the
// stacked multi-record simulator all implement it.
#pragma once

#include <memory>
#include <vector>

#include "alexcore/model.hpp"
#include "alexcore/spatial.hpp"

namespace alexcore {

class OutputSimulator {
 public:
  virtual ~OutputSimulator() = default;
  virtual int n_parameters() const = 0;  // length of theta (only the parameters being estimated)
  virtual int n_samples() const = 0;
  virtual int n_outputs() const = 0;
  // Y (n_samples x n_outputs). Throws SimulationError when the trial diverges.
  virtual void simulate(const VectorX& theta, MatrixX& Y) = 0;
  // An independent copy for parallel finite differences; nullptr if not clonable (then serial).
  virtual std::unique_ptr<OutputSimulator> clone() const { return nullptr; }
  // Optional analytic/IDAS output sensitivities dY/dtheta (one n_samples x n_outputs
  // matrix per parameter): return false if not provided.
  virtual bool sensitivities(const VectorX& theta, MatrixX& Y, std::vector<MatrixX>& dY) {
    (void)theta; (void)Y; (void)dY;
    return false;
  }
};

}  // namespace alexcore
