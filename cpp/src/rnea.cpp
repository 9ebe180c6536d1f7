#include "alexcore/algorithms.hpp"

namespace alexcore {

const VectorX& rnea(const Model& model, Data& data, const VectorX& q, const VectorX& v,
                    const VectorX& a, const std::vector<Force>* fext) {
  forward_kinematics(model, data, q, v);
  return rnea_from_kinematics(model, data, q, v, a, fext);
}

const VectorX& rnea_from_kinematics(const Model& model, Data& data, const VectorX& /*q*/, const VectorX& /*v*/,
                                    const VectorX& a, const std::vector<Force>* fext) {
  // The acceleration pass of forward kinematics: data.cJ already holds the
  // velocity-product accelerations of (q, v).
  for (int i = 0; i < model.nbodies(); ++i) {
    const Joint& j = model.joints[i];
    data.a[i] = joint_motion(j, data.S[i], a) + data.cJ[i];
    if (j.parent >= 0) data.a[i] += data.liMi[i].act_inv_motion(data.a[j.parent]);
  }
  Motion g_world = Motion::Zero();
  g_world.head<3>() = -model.gravity;  // gravity as an upward acceleration of the base
  for (int i = 0; i < model.nbodies(); ++i) {
    const Inertia& I = model.bodies[i].inertia;
    const Motion a_gf = data.a[i] + data.oMi[i].act_inv_motion(g_world);
    data.f[i] = I * a_gf + cross_force(data.v[i], I * data.v[i]);
    if (fext) data.f[i] -= (*fext)[i];
  }
  for (int i = model.nbodies() - 1; i >= 0; --i) {
    const Joint& j = model.joints[i];
    joint_project(j, data.S[i], data.f[i], data.tau);
    if (j.parent >= 0) data.f[j.parent] += data.liMi[i].act_force(data.f[i]);
  }
  return data.tau;
}

const VectorX& nonlinear_effects(const Model& model, Data& data, const VectorX& q,
                                 const VectorX& v) {
  return rnea(model, data, q, v, data.zero_v);
}

}  // namespace alexcore
