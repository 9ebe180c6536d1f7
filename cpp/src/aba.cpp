#include <Eigen/Cholesky>

#include "alexcore/algorithms.hpp"

namespace alexcore {

namespace {
using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
// Inverse of the joint-space articulated inertia S^T Ia S (symmetric positive definite).
void invert_spd(const SmallMatrix& D, SmallMatrix& Dinv) {
  Dinv.setIdentity(D.rows(), D.cols());
  if (D.rows() == 1) {
    Dinv(0, 0) = 1.0 / D(0, 0);
    return;
  }
  Eigen::LLT<SmallMatrix> llt(D);
  llt.solveInPlace(Dinv);
}
}  // namespace

// The loops over a joint's columns below keep every product fixed-size (6 x 6
// by 6); Eigen's products of the dynamic-width blocks cost more than the arithmetic.
const VectorX& aba(const Model& model, Data& data, const VectorX& q, const VectorX& v,
                   const VectorX& tau, const std::vector<Force>* fext) {
  forward_kinematics(model, data, q, v);  // also the velocity-product accelerations cJ
  const int n = model.nbodies();
  for (int i = 0; i < n; ++i) {
    const Inertia& I = model.bodies[i].inertia;
    data.Yc[i] = I.matrix();
    data.pA[i] = cross_force(data.v[i], I * data.v[i]);
    if (fext) data.pA[i] -= (*fext)[i];
  }
  SmallMatrix D;
  Matrix6x W;  // U D^-1
  for (int i = n - 1; i >= 0; --i) {
    const Joint& j = model.joints[i];
    const int nv = j.nv;
    Matrix6& Ia = data.Yc[i];
    Force& pa = data.pA[i];
    if (nv > 0) {
      const Matrix6x& S = data.S[i];
      Matrix6x& U = data.U[i];
      auto& u = data.u[i];
      D.resize(nv, nv);
      for (int c = 0; c < nv; ++c) U.col(c).noalias() = Ia * S.col(c);
      for (int c = 0; c < nv; ++c) {
        for (int r = 0; r < nv; ++r) D(r, c) = S.col(r).dot(U.col(c));
        u[c] = tau[j.idx_v + c] - S.col(c).dot(pa);
      }
      invert_spd(D, data.Dinv[i]);
      W.noalias() = U * data.Dinv[i];
      // Ia and pa become the articulated inertia and bias force seen through the joint.
      for (int c = 0; c < nv; ++c) {
        Ia.noalias() -= W.col(c) * U.col(c).transpose();
        pa += W.col(c) * u[c];
      }
    }
    pa.noalias() += Ia * data.cJ[i];
    if (j.parent >= 0) {
      data.Yc[j.parent] += data.liMi[i].act_inertia(Ia);
      data.pA[j.parent] += data.liMi[i].act_force(pa);
    }
  }
  Motion g_world = Motion::Zero();
  g_world.head<3>() = -model.gravity;
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1> rhs;
  for (int i = 0; i < n; ++i) {
    const Joint& j = model.joints[i];
    const Motion& a_parent = j.parent < 0 ? g_world : data.a_gf[j.parent];
    data.a_gf[i] = data.liMi[i].act_inv_motion(a_parent) + data.cJ[i];
    if (j.nv > 0) {
      rhs.resize(j.nv);
      for (int c = 0; c < j.nv; ++c) rhs[c] = data.u[i][c] - data.U[i].col(c).dot(data.a_gf[i]);
      data.ddq.segment(j.idx_v, j.nv).noalias() = data.Dinv[i] * rhs;
      data.a_gf[i] += joint_motion(j, data.S[i], data.ddq);
    }
  }
  return data.ddq;
}

}  // namespace alexcore
