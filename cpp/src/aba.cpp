#include "alexcore/algorithms.hpp"

namespace alexcore {

const VectorX& aba(const Model& model, Data& data, const VectorX& q, const VectorX& v,
                   const VectorX& tau, const std::vector<Force>* fext) {
  forward_kinematics(model, data, q, v);
  const int n = model.nbodies();
  for (int i = 0; i < n; ++i) {
    const Joint& j = model.joints[i];
    const Inertia& I = model.bodies[i].inertia;
    const Motion vJ = data.S[i] * v.segment(j.idx_v, j.nv);
    data.cJ[i] = joint_bias(j, q, v) + cross_motion(data.v[i], vJ);  // velocity-product acceleration
    data.Yc[i] = I.matrix();
    data.pA[i] = cross_force(data.v[i], I * data.v[i]);
    if (fext) data.pA[i] -= (*fext)[i];
  }
  for (int i = n - 1; i >= 0; --i) {
    const Joint& j = model.joints[i];
    Matrix6 Ia = data.Yc[i];
    Force pa = data.pA[i];
    if (j.nv > 0) {
      data.U[i] = data.Yc[i] * data.S[i];
      data.Dinv[i] = (data.S[i].transpose() * data.U[i]).inverse();
      data.u[i] = tau.segment(j.idx_v, j.nv) - data.S[i].transpose() * data.pA[i];
      Ia -= data.U[i] * data.Dinv[i] * data.U[i].transpose();
      pa += Ia * data.cJ[i] + data.U[i] * (data.Dinv[i] * data.u[i]);
    } else {
      pa += Ia * data.cJ[i];
    }
    if (j.parent >= 0) {
      const Matrix6 B = data.liMi[i].inverse().action();
      data.Yc[j.parent] += B.transpose() * Ia * B;
      data.pA[j.parent] += data.liMi[i].act_force(pa);
    }
  }
  Motion g_world = Motion::Zero();
  g_world.head<3>() = -model.gravity;
  for (int i = 0; i < n; ++i) {
    const Joint& j = model.joints[i];
    const Motion a_parent = j.parent < 0 ? g_world : data.a_gf[j.parent];
    data.a_gf[i] = data.liMi[i].act_inv_motion(a_parent) + data.cJ[i];
    if (j.nv > 0) {
      const auto qdd = (data.Dinv[i] * (data.u[i] - data.U[i].transpose() * data.a_gf[i])).eval();
      data.ddq.segment(j.idx_v, j.nv) = qdd;
      data.a_gf[i] += data.S[i] * qdd;
    }
  }
  return data.ddq;
}

}  // namespace alexcore
