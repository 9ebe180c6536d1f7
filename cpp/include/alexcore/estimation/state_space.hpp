// Models written as dx/dt = f(t, x, u, p), y = h(t, x, u, p), integrated by
// classical Runge-Kutta (RK4) between the record's sample times, with inputs
// linearly interpolated (or held) and optional sub-steps. Implemented in C++
// or, through the bindings, by Python callables.
#pragma once

#include <memory>
#include <vector>

#include "alexcore/estimation/output_simulator.hpp"

namespace alexcore {

class StateSpaceSystem {
 public:
  virtual ~StateSpaceSystem() = default;
  virtual int n_states() const = 0;
  virtual int n_inputs() const = 0;
  virtual int n_outputs() const = 0;
  virtual int n_parameters() const = 0;  // all parameters, fitted and fixed
  virtual void derivatives(double t, const VectorX& x, const VectorX& u, const VectorX& p,
                           VectorX& xdot) = 0;
  virtual void outputs(double t, const VectorX& x, const VectorX& u, const VectorX& p,
                       VectorX& y) = 0;
  // An independent copy for parallel finite differences; nullptr = serial only.
  virtual std::unique_ptr<StateSpaceSystem> clone() const { return nullptr; }
};

enum class InputInterpolation { Linear, Hold };

struct IntegrationOptions {
  int substeps = 1;  // RK4 steps per sample interval
  InputInterpolation inputs = InputInterpolation::Linear;
  double divergence_limit = 1e10;  // |x| beyond this (or non-finite) = diverged
};

struct StateSpaceRecord {
  VectorX t;  // strictly increasing sample times
  MatrixX U;  // n_samples x n_inputs
};

// Throws ModelError on inconsistent sizes or non-increasing times.
void check_record(const StateSpaceSystem& system, const StateSpaceRecord& record);

// Advances x over [t0, t0 + dt] (sub-steps included) with inputs u0 at t0, u1 at t0 + dt.
void propagate_state(StateSpaceSystem& system, double t0, double dt, const VectorX& u0,
                     const VectorX& u1, const VectorX& p, const IntegrationOptions& options,
                     VectorX& x);

// Y (n_samples x n_outputs), optionally the states X (n_samples x n_states).
// Throws SimulationError naming the time when the state diverges.
void simulate_state_space(StateSpaceSystem& system, const StateSpaceRecord& record,
                          const VectorX& p, const VectorX& x0, const IntegrationOptions& options,
                          MatrixX& Y, MatrixX* X = nullptr);

// The OutputSimulator of one record: theta = [p(free_parameters), x0(free_states)].
class StateSpaceSimulator : public OutputSimulator {
 public:
  StateSpaceSimulator(std::shared_ptr<StateSpaceSystem> system, StateSpaceRecord record,
                      VectorX p, VectorX x0, std::vector<int> free_parameters,
                      std::vector<int> free_states, IntegrationOptions options = {});

  int n_parameters() const override {
    return static_cast<int>(free_parameters_.size() + free_states_.size());
  }
  int n_samples() const override { return static_cast<int>(record_.t.size()); }
  int n_outputs() const override { return system_->n_outputs(); }
  void simulate(const VectorX& theta, MatrixX& Y) override;
  std::unique_ptr<OutputSimulator> clone() const override;

  // Full parameter and initial-state vectors for theta.
  void expand(const VectorX& theta, VectorX& p, VectorX& x0) const;
  VectorX theta() const;  // the current values of the free entries
  const StateSpaceRecord& record() const { return record_; }

 private:
  std::shared_ptr<StateSpaceSystem> system_;
  StateSpaceRecord record_;
  VectorX p_, x0_;
  std::vector<int> free_parameters_, free_states_;
  IntegrationOptions options_;
};

}  // namespace alexcore
