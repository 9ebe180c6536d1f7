// The constrained equations of motion as a DAE for SUNDIALS IDAS, in the
// stabilised index-2 form of Gear, Gupta and Leimkuhler (GGL):
//
//   q' = T(q) (v - G^T mu_g) - quat mu_quat      (nq)   kinematics, projected
//   M(q) v' + h(q, v) - Q(t, q, v, z) - G^T lambda  (nv)   dynamics, by RNEA
//   z' - phi(t, q, v, v', z)                     (nz)   auxiliary states (actuator, filters)
//   G(q) v                                       (nc)   velocity constraints
//   g(q); (|quat|^2 - 1) / 2 per quaternion      (nc + nquat) position constraints
//
// y = [q, v, z, lambda, mu]. The position constraints and unit quaternions hold
// to the Newton tolerance at every step (no drift), and the index is 2, which
// IDA integrates reliably with the algebraic variables excluded from the
// error test. See docs/dae.md.
#pragma once

#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "alexcore/system.hpp"

namespace alexcore {

// How IDAS' iteration matrix is made: from the analytic multibody derivatives
// with the force elements, constraint reactions and auxiliary rates
// differenced alone (dae_jacobian_analytic), or from difference quotients of
// the whole residual (dae_jacobian), kept as the reference.
enum class IterationMatrix { Analytic, DifferenceQuotients };

struct SimulationOptions {
  double rtol = 1e-6;
  double atol_q = 1e-8;   // positions [m], angles [rad], quaternions
  double atol_v = 1e-6;   // velocities
  double max_step = 0.0;  // 0: none (the integrator stops on every input kink, InputTable::kinks)
  double initial_step = 0.0;  // 0: IDAS' estimate (the filter-error fit restarts at every sample)
  long max_steps = 2'000'000;  // over the whole run
  double max_wall_s = 0.0;     // 0: no limit; else the run ends with SimulationError
  double newton_coefficient = 0.0;  // IDA's Newton convergence coefficient; 0: 1e-9 / rtol within [0.01, 0.33]
  IterationMatrix iteration_matrix = IterationMatrix::Analytic;
};

struct SimulationStats {
  long steps = 0, residual_evals = 0, jacobian_evals = 0, error_test_fails = 0, nonlinear_fails = 0;
  double wall_s = 0.0;
  double max_drift_m = 0.0;    // worst position-constraint violation at the outputs [m]
  double max_drift_rad = 0.0;  // worst orientation-constraint violation [rad]
};

// d(trajectory)/d(one parameter), sampled like the trajectory.
struct TrajectorySensitivity {
  MatrixX q, v, vdot;
};

struct Trajectory {
  VectorX t;
  MatrixX q;       // N x nq
  MatrixX v;       // N x nv
  MatrixX vdot;    // N x nv
  MatrixX z;       // N x nz auxiliary states
  MatrixX lambda;  // N x nc (constraint forces, in the units of the rows)
  SimulationStats stats;
  std::vector<TrajectorySensitivity> sensitivities;  // one per requested parameter (SensitivityRequest)
};

struct State {
  VectorX q, v;
  VectorX z;  // auxiliary states; empty: at rest for the first commands
};

// Layout of the DAE vector.
struct DaeLayout {
  int nq, nv, nz, nc, nquat;
  std::vector<int> quat_offsets;  // index in q of each quaternion
  int size() const { return nq + nv + nz + nc + nc + nquat; }
  int iv() const { return nq; }
  int iz() const { return nq + nv; }
  int ilambda() const { return nq + nv + nz; }
  int imu() const { return nq + nv + nz + nc; }
  explicit DaeLayout(const System& sys);
};

// Workspace of the residual: all buffers sized once.
struct DaeWorkspace {
  DaeWorkspace(const System& sys, const VectorX& params, const InputTable& inputs);
  const System& sys;
  VectorX p;  // a copy: the sensitivity residual moves single entries
  const InputTable& inputs;
  DaeLayout layout;
  Data data;
  std::vector<Force> fext;
  VectorX tau_f, u, g, q, v, qd, vd, w, zdot;
  VectorX yj, ypj, rj;  // the Jacobian's perturbed arguments and residual
  MatrixX G;
  // dae_jacobian_analytic's: the body motions moved along one column, the
  // parts of the residual that see them (at the base point and moved), and
  // the tangent-space columns before they are mapped to q's coordinates.
  struct Analytic {
    explicit Analytic(const System& sys);
    Data moved;
    std::vector<int> column_body, subtree_end;  // the body a v-column moves; one past its subtree's last body
    int moved_first = 0, moved_end = 0;         // the bodies moved now
    std::vector<Force> fext_elements, fext_all, fext, of;
    VectorX tau_elements, tau_all, tau, zdot, gv0, gv, u, z, q, v, torques;
    MatrixX tangent, T, K;  // tangent: (nv + nz + 2 nc) x nv; q' = T v; K: the kinematic rows' q-derivative
  } analytic;
  long evals = 0;
  std::chrono::steady_clock::time_point deadline;
  bool has_deadline = false;
};

// F(t, y, y') for IDA; returns false if it is not finite (IDA then cuts the step).
bool dae_residual(DaeWorkspace& ws, double t, const double* y, const double* yp, double* r);

// Residuals of the forward sensitivity equations (IDAS' resS), one per
// requested parameter: directional difference quotients of F along
// (s_k, s'_k, e_k) with a small fixed step eps[k] per parameter, so that
// they are linear in the sensitivities to the difference error, from r =
// F(t, y, y'), which IDAS hands over (its resval, F at the converged states).
// IDAS' own quotients (step sqrt(rtol)) gave ALEX wrong sensitivities and
// corrector failures (docs/estimation.md).
bool dae_sensitivity_residual(DaeWorkspace& ws, double t, const double* y, const double* yp, const double* r,
                              const std::vector<int>& parameters, const std::vector<double>& eps,
                              const double* const* yS, const double* const* ypS, double* const* rS);


// The iteration matrix dF/dy + cj dF/dy' for IDA (N x N, column-major into J):
// difference quotients with IDA's increments (h the step, ewt the error
// weights) in the q, v and z columns; the lambda and mu columns analytic.
// Returns false if a residual is not finite.
bool dae_jacobian(DaeWorkspace& ws, double t, double cj, double h, const double* y, const double* yp,
                  const double* r, const double* ewt, double* J);

// The same matrix from rnea_derivatives and the joint motion columns; the
// force elements, the constraint reactions and the auxiliary rates, which see
// the bodies' poses, velocities and accelerations, by difference quotients of
// those parts alone with the body motions moved to first order along each
// column (docs/dae.md, "The iteration matrix"). Exact at mu_g = 0 (the GGL
// multipliers' value on the solution): it leaves out the q-derivative of the
// projection term T G^T mu_g.
bool dae_jacobian_analytic(DaeWorkspace& ws, double t, double cj, double h, const double* y, const double* yp,
                           const double* ewt, double* J);

// IDA's difference increment for y_j (idaDlsDenseDQJac), signed along the
// motion (h y'), so that at a kink both matrices take the same one-sided
// derivative.
double dae_increment(double y, double yp, double h, double ewt);

// The lambda and mu columns of the iteration matrix, exact in both methods
// (F is linear in the multipliers and free of their rates); G is the
// constraint Jacobian at y's q.
void dae_multiplier_columns(const DaeWorkspace& ws, const double* y, const MatrixX& G, Eigen::Map<MatrixX>& J);

// What entry i of the DAE vector (or row i of F) is, for messages: "v[2] of
// joint 'canopy'", "auxiliary state 3 of force element 'apparent_mass'".
std::string dae_variable_name(const System& sys, const DaeLayout& layout, int i);

// Constraint violation of g in metres (coincidence, distance rows) and radians (perpendicularity rows).
void constraint_drift(const System& sys, const VectorX& g, double& metres, double& radians);

// Consistent initial conditions: q projected onto g(q) = 0 (Gauss-Newton,
// minimum-norm steps), v onto G v = 0, then v' and lambda from the KKT
// system. Throws ModelError for redundant constraints or a violation that
// cannot be repaired, naming the constraints.
struct ConsistentState {
  VectorX q, v, z, vdot, zdot, lambda;
};
ConsistentState consistent_state(const System& sys, const VectorX& params, const InputTable& inputs,
                                 double t0, const VectorX& q0, const VectorX& v0, const VectorX& z0 = VectorX());

// A parameter's scale for sensitivities (IDAS' pbar) and the difference
// steps taken relative to it: |p|, or 1 for a parameter at 0.
inline double parameter_scale(double p) { return p != 0.0 ? std::abs(p) : 1.0; }

// Forward sensitivities of the trajectory with respect to some parameters:
// IDAS' staggered corrector on the sensitivity equations, their residuals by
// dae_sensitivity_residual, a first correction within tolerance accepted
// without a second iteration, sensitivities kept out of the error test (the
// step sequence is the nominal run's).
// docs/estimation.md has the measurements behind these choices.
struct SensitivityRequest {
  std::vector<int> parameters;  // indices into params
  // d x0 / d params[k] per requested parameter when x0 depends on the
  // parameters (a trim); empty: it does not. q in its coordinates (a
  // quaternion's four numbers), z may be empty (at rest for the commands).
  std::vector<State> initial;
  // The typical magnitude of each requested parameter, in place of
  // parameter_scale(params[i]): a fit passes its start's, as |p| collapses
  // for a parameter that passes near 0 and its steps then drown in
  // round-off (docs/estimation.md, "Sensitivity scales"). Empty: |p|.
  std::vector<double> scales;
  double scale(const VectorX& params, int k) const {
    return scales.empty() ? parameter_scale(params[parameters[k]]) : scales[k];
  }
};

// Integrates from x0 at t_out[0] and reports the state at every t_out; with
// a request also the state's sensitivities (Trajectory::sensitivities).
Trajectory simulate(const System& sys, const VectorX& params, const InputTable& inputs,
                    const State& x0, const VectorX& t_out, const SimulationOptions& opt = {},
                    const SensitivityRequest* sensitivity = nullptr);

}  // namespace alexcore
