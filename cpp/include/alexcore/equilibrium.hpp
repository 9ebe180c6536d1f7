// Steady states of a constrained system and its linearisation about them.
#pragma once

#include "alexcore/dae.hpp"

namespace alexcore {

// Constrained forward dynamics: v' and lambda from the KKT system
// [M -G^T; G 0] [v'; lambda] = [Q - h; -gamma].
// u are the effective inputs and z the auxiliary states (null when there are none).
void constrained_accelerations(const System& sys, const VectorX& p, const VectorX& u, double t,
                               const VectorX& q, const VectorX& v, const double* z, VectorX& vdot,
                               VectorX& lambda);

struct SteadyStateProblem {
  VectorX q, v;                 // initial guess; v components not free are held
  std::vector<int> free_q;      // tangent directions of q that may move (default: all)
  std::vector<int> free_v;      // velocity components that may change (default: none)
  double t = 0.0;
  double tol = 1e-10;           // on the scaled residual
  int max_iterations = 100;
};

struct SteadyState {
  VectorX q, v, lambda;
  double residual = 0.0;  // max |residual| (N, N m) of the dynamics rows
  int iterations = 0;
};

// Solves v' = 0 (dynamics), g(q) = 0 and G v = 0 for the free unknowns and
// lambda by Levenberg-Marquardt (finite-difference Jacobian of the DAE
// residual). Throws SimulationError if it does not converge.
SteadyState solve_steady_state(const System& sys, const VectorX& p, const InputTable& inputs,
                               const SteadyStateProblem& problem);

// The glide trim of a free-flying system (root joint free): the steady state
// with the root's position and yaw held, its linear velocity, the rest of its
// attitude and the internal geometry free, from the guess (q, v) at time t.
// Flight.trim and the fit's re-trim (flight_output_simulator.cpp) both solve it here.
SteadyState glide_trim(const System& sys, const VectorX& p, const InputTable& inputs, const VectorX& q,
                       const VectorX& v, double t, int max_iterations);

// Linearised dynamics about (q, v) on the constraint manifold (auxiliary
// states held at rest: actuator and filter dynamics are not in A), in reduced
// coordinates y: q = q* (+) N y, v = v* + N y'. Returns A (2 ndof square),
// with x = [y; y'] and x' = A x, and the basis N (nv x ndof). Derivatives by
// Ridders' extrapolated central differences (error estimate in max_error).
// (q, v) need not be a steady state: then A is the deviations' dynamics.
// N is an orthonormal basis of the null space of the constraint Jacobian; with
// `near` (nv x ndof) given, the one closest to it (its projection onto the
// null space, orthonormalised), so that linearisations at neighbouring states
// share their coordinates.
struct Linearization {
  MatrixX A, N;
  double max_error = 0.0;
};
Linearization linearize(const System& sys, const VectorX& p, const InputTable& inputs, double t,
                        const VectorX& q, const VectorX& v, const MatrixX& near = MatrixX());

// Ridders' polynomial extrapolation of central differences of f along a
// direction: returns df, and the error estimate in err.
VectorX ridders_derivative(const std::function<VectorX(double)>& f, double h0, double& err);

}  // namespace alexcore
