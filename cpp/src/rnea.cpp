#include "alexcore/algorithms.hpp"

namespace alexcore {

const VectorX& rnea(const Model& model, Data& data, const VectorX& q, const VectorX& v,
                    const VectorX& a, const std::vector<Force>* fext) {
  forward_kinematics(model, data, q, v, a);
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
