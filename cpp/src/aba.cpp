#include <Eigen/Cholesky>

#include "alexcore/algorithms.hpp"

namespace alexcore {

namespace {
using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
// Inverse of the joint-space articulated inertia S^T Ia S (symmetric positive definite).
void invert_spd(const SmallMatrix& D, SmallMatrix& Dinv) {
  if (D.rows() == 1) {
    Dinv(0, 0) = 1.0 / D(0, 0);
    return;
  }
  Dinv.setIdentity(D.rows(), D.cols());
  Eigen::LLT<SmallMatrix> llt(D);
  llt.solveInPlace(Dinv);
}
}  // namespace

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
  for (int i = n - 1; i >= 0; --i) {
    const Joint& j = model.joints[i];
    Matrix6& Ia = data.Yc[i];
    Force& pa = data.pA[i];
    if (j.nv > 0) {
      const auto& S = data.S[i];
      data.U[i].noalias() = Ia * S;
      D.noalias() = S.transpose() * data.U[i];
      invert_spd(D, data.Dinv[i]);
      data.u[i] = tau.segment(j.idx_v, j.nv);
      data.u[i].noalias() -= S.transpose() * pa;
      // Ia and pa become the articulated inertia and bias force seen through the joint.
      Ia.noalias() -= data.U[i] * (data.Dinv[i] * data.U[i].transpose());
      pa.noalias() += data.U[i] * (data.Dinv[i] * data.u[i]);
    }
    pa.noalias() += Ia * data.cJ[i];
    if (j.parent >= 0) {
      const Matrix6 B = data.liMi[i].inverse().action();
      data.Yc[j.parent].noalias() += B.transpose() * Ia * B;
      data.pA[j.parent] += data.liMi[i].act_force(pa);
    }
  }
  Motion g_world = Motion::Zero();
  g_world.head<3>() = -model.gravity;
  for (int i = 0; i < n; ++i) {
    const Joint& j = model.joints[i];
    const Motion& a_parent = j.parent < 0 ? g_world : data.a_gf[j.parent];
    data.a_gf[i] = data.liMi[i].act_inv_motion(a_parent) + data.cJ[i];
    if (j.nv > 0) {
      auto qdd = data.ddq.segment(j.idx_v, j.nv);
      qdd.noalias() = data.Dinv[i] * (data.u[i] - data.U[i].transpose() * data.a_gf[i]);
      data.a_gf[i].noalias() += data.S[i] * qdd;
    }
  }
  return data.ddq;
}

}  // namespace alexcore
