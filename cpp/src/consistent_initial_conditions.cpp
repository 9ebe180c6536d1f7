#include <sstream>

#include <Eigen/Dense>

#include "alexcore/algorithms.hpp"
#include "alexcore/dae.hpp"
#include "alexcore/equilibrium.hpp"

namespace alexcore {

namespace {
// Names of the constraints whose rows are linearly dependent on the others.
std::string redundant_rows(const System& sys, const MatrixX& G, int& rank) {
  Eigen::ColPivHouseholderQR<MatrixX> qr(G.transpose());
  qr.setThreshold(1e-9);
  rank = static_cast<int>(qr.rank());
  std::ostringstream names;
  for (int k = rank; k < G.rows(); ++k) {
    const int row = qr.colsPermutation().indices()[k];
    names << (k > rank ? ", " : "") << "'" << constraint_row_name(sys, row) << "' (row " << row << ")";
  }
  return names.str();
}
}  // namespace

ConsistentState consistent_state(const System& sys, const VectorX& params, const InputTable& inputs,
                                 double t0, const VectorX& q0, const VectorX& v0, const VectorX& z0) {
  const Model& model = sys.model;
  check_configuration(model, q0);
  check_velocity(model, v0, "v0");
  if (params.size() != static_cast<int>(sys.parameters.names.size()))
    throw ModelError("parameter vector has the wrong size");
  Data data(model);
  const int nc = sys.n_constraint_rows();
  ConsistentState s;
  s.q = normalize(model, q0);
  s.v = v0;
  VectorX g;
  MatrixX G;
  if (nc > 0) {
    double m = 0, rad = 0;
    forward_kinematics(model, data, s.q);
    constraint_jacobian(sys, data, s.q, G);
    int rank = 0;
    const std::string dependent = redundant_rows(sys, G, rank);
    if (rank < nc)
      throw ModelError("redundant constraints: " + dependent + " depend on the other constraint rows (rank " +
                       std::to_string(rank) + " of " + std::to_string(nc) +
                       "); remove them or use a constraint with fewer rows");
    for (int it = 0;; ++it) {
      forward_kinematics(model, data, s.q);
      constraint_residual(sys, data, s.q, g);
      constraint_drift(sys, g, m, rad);
      if (m < 1e-12 && rad < 1e-12) break;
      constraint_jacobian(sys, data, s.q, G);
      Eigen::Index worst = 0;
      g.cwiseAbs().maxCoeff(&worst);
      if (it == 60 || !g.allFinite()) {
        std::ostringstream msg;
        msg << "constraint '" << constraint_row_name(sys, static_cast<int>(worst)) << "' is violated by "
            << g.cwiseAbs().maxCoeff() << " at the initial state and cannot be satisfied near it";
        throw ModelError(msg.str());
      }
      const VectorX step = -G.transpose() * (G * G.transpose()).ldlt().solve(g);
      s.q = integrate(model, s.q, step);
    }
    forward_kinematics(model, data, s.q);
    constraint_jacobian(sys, data, s.q, G);
    s.v -= G.transpose() * (G * G.transpose()).ldlt().solve(G * s.v);
  }
  s.z = z0.size() ? z0 : steady_aux(sys, inputs, params, t0);
  if (s.z.size() != sys.n_aux()) throw ModelError("auxiliary states have the wrong size");
  VectorX u;
  effective_inputs(sys, inputs, params, t0, s.z.data(), u);
  constrained_accelerations(sys, params, u, t0, s.q, s.v, s.z.data(), s.vdot, s.lambda);
  s.zdot = VectorX::Zero(s.z.size());
  if (s.z.size() > 0) {
    forward_kinematics(model, data, s.q, s.v, s.vdot);
    aux_rates(sys, inputs, data, t0, s.q, s.v, u, params, s.z.data(), s.zdot.data());
  }
  return s;
}

}  // namespace alexcore
