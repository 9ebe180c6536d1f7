#include <cmath>
#include <sstream>

#include "alexcore/estimation/state_space.hpp"
#include "alexcore/interrupt.hpp"

namespace alexcore {

void check_record(const StateSpaceSystem& system, const StateSpaceRecord& record) {
  const int N = static_cast<int>(record.t.size());
  if (N < 2) throw ModelError("a record needs at least two samples");
  if (record.U.rows() != N || record.U.cols() != system.n_inputs())
    throw ModelError("inputs are " + std::to_string(record.U.rows()) + " x " + std::to_string(record.U.cols()) +
                     ", expected " + std::to_string(N) + " samples x " + std::to_string(system.n_inputs()) + " inputs");
  if (!record.U.allFinite()) throw ModelError("inputs contain NaN or infinite values");
  for (int k = 1; k < N; ++k)
    if (!(record.t[k] > record.t[k - 1]))
      throw ModelError("sample times must increase strictly (sample " + std::to_string(k) + ")");
}

void propagate_state(StateSpaceSystem& system, double t0, double dt, const VectorX& u0, const VectorX& u1,
                     const VectorX& p, const IntegrationOptions& options, VectorX& x) {
  const int m = std::max(options.substeps, 1);
  const double h = dt / m;
  const bool linear = options.inputs == InputInterpolation::Linear;
  auto input = [&](double s) -> VectorX { return linear ? VectorX(u0 + s * (u1 - u0)) : u0; };
  VectorX k1, k2, k3, k4;
  for (int i = 0; i < m; ++i) {
    const double s0 = static_cast<double>(i) / m, sh = (i + 0.5) / m, s1 = (i + 1.0) / m;
    const double t = t0 + i * h;
    const VectorX um = input(sh);
    system.derivatives(t, x, input(s0), p, k1);
    if (k1.size() != x.size())
      throw ModelError("f returned " + std::to_string(k1.size()) + " derivatives, the model has " +
                       std::to_string(x.size()) + " states");
    system.derivatives(t + 0.5 * h, x + 0.5 * h * k1, um, p, k2);
    system.derivatives(t + 0.5 * h, x + 0.5 * h * k2, um, p, k3);
    system.derivatives(t + h, x + h * k3, input(s1), p, k4);
    x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
}

void simulate_state_space(StateSpaceSystem& system, const StateSpaceRecord& record, const VectorX& p,
                          const VectorX& x0, const IntegrationOptions& options, MatrixX& Y, MatrixX* X) {
  const int N = static_cast<int>(record.t.size()), nx = system.n_states(), ny = system.n_outputs();
  if (x0.size() != nx) throw ModelError("x0 has " + std::to_string(x0.size()) + " entries, the model has " +
                                        std::to_string(nx) + " states");
  if (p.size() != system.n_parameters())
    throw ModelError("p has " + std::to_string(p.size()) + " entries, the model has " +
                     std::to_string(system.n_parameters()) + " parameters");
  Y.resize(N, ny);
  if (X) X->resize(N, nx);
  VectorX x = x0, y;
  for (int k = 0; k < N; ++k) {
    check_interrupt();
    if (k > 0)
      propagate_state(system, record.t[k - 1], record.t[k] - record.t[k - 1], record.U.row(k - 1).transpose(),
                      record.U.row(k).transpose(), p, options, x);
    if (!x.allFinite() || x.lpNorm<Eigen::Infinity>() > options.divergence_limit) {
      std::ostringstream m;
      m << "the state diverges at t = " << record.t[k] << " s";
      throw SimulationError(m.str());
    }
    system.outputs(record.t[k], x, record.U.row(k).transpose(), p, y);
    if (y.size() != ny) throw ModelError("h returned " + std::to_string(y.size()) + " outputs, expected " + std::to_string(ny));
    Y.row(k) = y.transpose();
    if (X) X->row(k) = x.transpose();
  }
}

StateSpaceSimulator::StateSpaceSimulator(std::shared_ptr<StateSpaceSystem> system, StateSpaceRecord record,
                                         VectorX p, VectorX x0, std::vector<int> free_parameters,
                                         std::vector<int> free_states, IntegrationOptions options)
    : system_(std::move(system)), record_(std::move(record)), p_(std::move(p)), x0_(std::move(x0)),
      free_parameters_(std::move(free_parameters)), free_states_(std::move(free_states)), options_(options) {
  if (!system_) throw ModelError("StateSpaceSimulator without a system");
  check_record(*system_, record_);
  if (p_.size() != system_->n_parameters()) throw ModelError("p has the wrong length");
  if (x0_.size() != system_->n_states()) throw ModelError("x0 has the wrong length");
  for (int i : free_parameters_)
    if (i < 0 || i >= p_.size()) throw ModelError("free parameter index out of range");
  for (int i : free_states_)
    if (i < 0 || i >= x0_.size()) throw ModelError("free initial-state index out of range");
}

void StateSpaceSimulator::expand(const VectorX& theta, VectorX& p, VectorX& x0) const {
  if (theta.size() != n_parameters())
    throw ModelError("theta has " + std::to_string(theta.size()) + " entries, expected " + std::to_string(n_parameters()));
  p = p_;
  x0 = x0_;
  const int np = static_cast<int>(free_parameters_.size());
  for (int i = 0; i < np; ++i) p[free_parameters_[i]] = theta[i];
  for (size_t i = 0; i < free_states_.size(); ++i) x0[free_states_[i]] = theta[np + i];
}

VectorX StateSpaceSimulator::theta() const {
  VectorX t(n_parameters());
  const int np = static_cast<int>(free_parameters_.size());
  for (int i = 0; i < np; ++i) t[i] = p_[free_parameters_[i]];
  for (size_t i = 0; i < free_states_.size(); ++i) t[np + i] = x0_[free_states_[i]];
  return t;
}

void StateSpaceSimulator::simulate(const VectorX& theta, MatrixX& Y) {
  VectorX p, x0;
  expand(theta, p, x0);
  simulate_state_space(*system_, record_, p, x0, options_, Y);
}

std::unique_ptr<OutputSimulator> StateSpaceSimulator::clone() const {
  std::unique_ptr<StateSpaceSystem> s = system_->clone();
  if (!s) return nullptr;
  return std::make_unique<StateSpaceSimulator>(std::shared_ptr<StateSpaceSystem>(std::move(s)), record_, p_, x0_,
                                               free_parameters_, free_states_, options_);
}

}  // namespace alexcore
