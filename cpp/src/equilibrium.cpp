#include <Eigen/Dense>
#include <sstream>

#include "alexcore/algorithms.hpp"
#include "alexcore/equilibrium.hpp"
#include "alexcore/parameter_check.hpp"

namespace alexcore {

void constrained_accelerations(const System& sys, const VectorX& p, const VectorX& u, double t,
                               const VectorX& q, const VectorX& v, const double* z, VectorX& vdot,
                               VectorX& lambda) {
  const Model& model = sys.model;
  const int nv = model.nv, nc = sys.n_constraint_rows();
  Data data(model);
  std::vector<Force> fext(model.nbodies(), Force::Zero());
  VectorX tau_f;
  forward_kinematics(model, data, q, v);
  apply_forces(sys, data, t, q, v, u, p, fext, tau_f, z);
  const VectorX bias = rnea(model, data, q, v, VectorX::Zero(nv), &fext) - tau_f;
  MatrixX K = MatrixX::Zero(nv + nc, nv + nc);
  VectorX rhs(nv + nc);
  K.topLeftCorner(nv, nv) = crba(model, data, q);
  rhs.head(nv) = -bias;
  if (nc > 0) {
    VectorX gamma;
    MatrixX G;
    forward_kinematics(model, data, q, v, VectorX::Zero(nv));
    constraint_bias(sys, data, q, v, gamma);
    constraint_jacobian(sys, data, q, G);
    K.topRightCorner(nv, nc) = -G.transpose();
    K.bottomLeftCorner(nc, nv) = G;
    rhs.tail(nc) = -gamma;
  }
  const VectorX x = K.partialPivLu().solve(rhs);
  if (!x.allFinite()) throw ModelError("constrained accelerations are not finite: singular mass matrix or constraints");
  vdot = x.head(nv);
  lambda = x.tail(nc);
}

namespace {
// q moved onto g(q) = 0 by minimum-norm Gauss-Newton steps.
VectorX project_configuration(const System& sys, Data& data, const VectorX& q0) {
  VectorX q = q0, g;
  MatrixX G;
  for (int it = 0; it < 30; ++it) {
    forward_kinematics(sys.model, data, q);
    constraint_residual(sys, data, q, g);
    if (g.size() == 0 || g.cwiseAbs().maxCoeff() < 1e-13) break;
    constraint_jacobian(sys, data, q, G);
    q = integrate(sys.model, q, -G.transpose() * (G * G.transpose()).ldlt().solve(g));
  }
  return q;
}
}  // namespace

SteadyState solve_steady_state(const System& sys, const VectorX& p, const InputTable& inputs,
                               const SteadyStateProblem& pb) {
  const Model& model = sys.model;
  check_parameter_values(sys, p);
  check_configuration(model, pb.q);
  check_velocity(model, pb.v);
  std::vector<int> free_q = pb.free_q;
  if (free_q.empty())
    for (int i = 0; i < model.nv; ++i) free_q.push_back(i);
  const int nq_f = static_cast<int>(free_q.size()), nv_f = static_cast<int>(pb.free_v.size());
  DaeWorkspace ws(sys, p, inputs);
  const DaeLayout& L = ws.layout;
  Data data(model);
  VectorX y = VectorX::Zero(L.size()), yp = VectorX::Zero(L.size()), r(L.size());
  MatrixX G;
  // Dynamics residual at v' = 0 with the constraint forces that balance it
  // best removed: what is left must vanish in equilibrium.
  const VectorX z_rest = steady_aux(sys, inputs, p, pb.t);
  y.segment(L.iz(), L.nz) = z_rest;
  auto unbalanced = [&](const VectorX& q, const VectorX& v, VectorX& lambda) {
    y.head(L.nq) = q;
    y.segment(L.iv(), L.nv) = v;
    tangent_apply(model, q, v, yp.head(L.nq));
    dae_residual(ws, pb.t, y.data(), yp.data(), r.data());
    VectorX rv = r.segment(L.iv(), L.nv);
    lambda = VectorX::Zero(L.nc);
    if (L.nc > 0) {
      G = ws.G;
      lambda = (G * G.transpose()).ldlt().solve(G * rv);
      rv -= G.transpose() * lambda;
    }
    return rv;
  };
  VectorX q = project_configuration(sys, data, pb.q), v = pb.v, lambda;
  double res = 0.0, mu = 1e-6;
  int it = 0;
  for (;; ++it) {
    forward_kinematics(model, data, q);
    MatrixX N = MatrixX::Identity(model.nv, model.nv);
    if (L.nc > 0) {
      constraint_jacobian(sys, data, q, G);
      Eigen::JacobiSVD<MatrixX> svd(G, Eigen::ComputeFullV);
      N = svd.matrixV().rightCols(model.nv - svd.rank());
    }
    const int nd = static_cast<int>(N.cols());
    // Unknowns: free tangent directions of q (moved within the constraint
    // manifold by the projection) and the free velocities.
    auto state = [&](const VectorX& z, VectorX& qz, VectorX& vz) {
      VectorX dq = VectorX::Zero(model.nv);
      for (int k = 0; k < nq_f; ++k) dq[free_q[k]] = z[k];
      qz = project_configuration(sys, data, integrate(model, q, dq));
      vz = v;
      for (int k = 0; k < nv_f; ++k) vz[pb.free_v[k]] += z[nq_f + k];
    };
    auto F = [&](const VectorX& z) {
      VectorX qz, vz, lam;
      state(z, qz, vz);
      const VectorX rv = unbalanced(qz, vz, lam);
      VectorX out(nd + (nv_f > 0 ? L.nc : 0));
      out.head(nd) = N.transpose() * rv;
      if (nv_f > 0 && L.nc > 0) out.tail(L.nc) = ws.G * vz;
      return out;
    };
    const int nz = nq_f + nv_f;
    const VectorX F0 = F(VectorX::Zero(nz));
    res = F0.cwiseAbs().maxCoeff();
    if (res <= pb.tol || it >= pb.max_iterations) break;
    MatrixX J(F0.size(), nz);
    for (int k = 0; k < nz; ++k) {
      VectorX zk = VectorX::Zero(nz);
      zk[k] = 1e-6;
      J.col(k) = (F(zk) - F(-zk)) / 2e-6;
    }
    // Levenberg-Marquardt step (Marquardt scaling), accepted when it reduces |F|.
    const MatrixX JtJ = J.transpose() * J;
    const VectorX g = J.transpose() * F0;
    bool improved = false;
    for (int tries = 0; tries < 30 && !improved; ++tries) {
      MatrixX H = JtJ;
      H.diagonal() += mu * JtJ.diagonal().cwiseMax(1e-12);
      const VectorX step = -H.ldlt().solve(g);
      const VectorX F1 = F(step);
      if (F1.allFinite() && F1.squaredNorm() < F0.squaredNorm()) {
        VectorX qz, vz;
        state(step, qz, vz);
        q = qz;
        v = vz;
        mu = std::max(mu / 10.0, 1e-12);
        improved = true;
      } else {
        mu *= 10.0;
      }
    }
    if (!improved) break;
  }
  if (!(res <= pb.tol)) {
    std::ostringstream msg;
    msg << "steady state not found after " << it << " iterations: unbalanced generalised force " << res
        << " (tolerance " << pb.tol << ")";
    throw SimulationError(msg.str());
  }
  SteadyState out;
  out.q = q;
  out.v = v;
  unbalanced(q, v, out.lambda);
  out.residual = res;
  out.iterations = it;
  return out;
}

namespace {
// ad_{v*} applied to a tangent perturbation, per joint (free flyer: SE(3), ball: SO(3)).
VectorX adjoint_term(const Model& model, const VectorX& v_star, const VectorX& dq) {
  VectorX out = VectorX::Zero(model.nv);
  for (const Joint& j : model.joints) {
    const int i = j.idx_v;
    if (j.type == JointType::FreeFlyer) {
      const Vector3 vl = v_star.segment<3>(i), w = v_star.segment<3>(i + 3);
      out.segment<3>(i) = w.cross(dq.segment<3>(i)) + vl.cross(dq.segment<3>(i + 3));
      out.segment<3>(i + 3) = w.cross(dq.segment<3>(i + 3));
    } else if (j.type == JointType::Spherical) {
      out.segment<3>(i) = v_star.segment<3>(i).cross(dq.segment<3>(i));
    }
  }
  return out;
}
}  // namespace

Linearization linearize(const System& sys, const VectorX& p, const InputTable& inputs, double t,
                        const VectorX& q, const VectorX& v, const MatrixX& near) {
  const Model& model = sys.model;
  check_configuration(model, q);
  check_velocity(model, v);
  Linearization lin;
  const int nc = sys.n_constraint_rows();
  if (nc > 0) {
    Data data(model);
    MatrixX G;
    forward_kinematics(model, data, q);
    constraint_jacobian(sys, data, q, G);
    Eigen::JacobiSVD<MatrixX> svd(G, Eigen::ComputeFullV);
    const int rank = static_cast<int>(svd.rank());
    lin.N = svd.matrixV().rightCols(model.nv - rank);
  } else {
    lin.N = MatrixX::Identity(model.nv, model.nv);
  }
  if (near.size() > 0) {
    if (near.rows() != model.nv || near.cols() != lin.N.cols())
      throw ModelError("linearize: the basis to stay near must be nv x " + std::to_string(lin.N.cols()) + " (" +
                       std::to_string(model.nv) + " x " + std::to_string(lin.N.cols()) + ")");
    // N (N^T near) is near's projection; its polar factor the orthonormal basis closest to near.
    Eigen::JacobiSVD<MatrixX> svd(lin.N.transpose() * near, Eigen::ComputeFullU | Eigen::ComputeFullV);
    if (svd.singularValues().minCoeff() < 0.5)
      throw ModelError("linearize: the basis to stay near is far from this state's constraint manifold");
    lin.N = lin.N * (svd.matrixU() * svd.matrixV().transpose());
  }
  const MatrixX& N = lin.N;
  const int nd = static_cast<int>(N.cols());
  VectorX u, vdot, lambda;
  const VectorX z_rest = steady_aux(sys, inputs, p, t);
  effective_inputs(sys, inputs, p, t, z_rest.data(), u);
  auto f = [&](const VectorX& x) {
    const VectorX dq = N * x.head(nd);
    const VectorX qq = integrate(model, q, dq);
    const VectorX vv = v + N * x.tail(nd);
    constrained_accelerations(sys, p, u, t, qq, vv, z_rest.data(), vdot, lambda);
    VectorX out(2 * nd);
    out.head(nd) = x.tail(nd) - N.transpose() * adjoint_term(model, v, dq);
    out.tail(nd) = N.transpose() * vdot;
    return out;
  };
  lin.A.resize(2 * nd, 2 * nd);
  for (int k = 0; k < 2 * nd; ++k) {
    double err = 0.0;
    lin.A.col(k) = ridders_derivative(
        [&](double h) {
          VectorX x = VectorX::Zero(2 * nd);
          x[k] = h;
          return f(x);
        },
        1e-3, err);
    lin.max_error = std::max(lin.max_error, err);
  }
  return lin;
}

SteadyState glide_trim(const System& sys, const VectorX& p, const InputTable& inputs, const VectorX& q,
                       const VectorX& v, double t, int max_iterations) {
  SteadyStateProblem pb;
  pb.q = q;
  pb.v = v;
  for (int i = 0; i < sys.model.nv; ++i)
    if (i > 2 && i != 5) pb.free_q.push_back(i);  // the root's position (0-2) and yaw (5) held
  pb.free_v = {0, 1, 2};
  pb.t = t;
  pb.tol = 1e-8;
  pb.max_iterations = max_iterations;
  return solve_steady_state(sys, p, inputs, pb);
}

}  // namespace alexcore
