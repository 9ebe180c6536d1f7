#include "alexcore/algorithms.hpp"

namespace alexcore {

namespace {
// One pass from the root: poses; with v velocities and the velocity-product
// accelerations cJ; with a accelerations.
void kinematics_pass(const Model& model, Data& data, const VectorX& q, const VectorX* v,
                     const VectorX* a) {
  SE3 MJ;
  for (int i = 0; i < model.nbodies(); ++i) {
    const Joint& j = model.joints[i];
    const int p = j.parent;
    joint_calc(j, q, MJ, data.S[i]);
    data.liMi[i] = j.placement * MJ;
    data.oMi[i] = p < 0 ? data.liMi[i] : data.oMi[p] * data.liMi[i];
    for (int c = 0; c < j.nv; ++c) data.J.col(j.idx_v + c) = data.oMi[i].act_motion(data.S[i].col(c));
    if (!v) continue;
    const Motion vJ = joint_motion(j, data.S[i], *v);
    data.v[i] = p < 0 ? vJ : Motion(data.liMi[i].act_inv_motion(data.v[p]) + vJ);
    data.cJ[i] = joint_bias(j, data.S[i], *v) + cross_motion(data.v[i], vJ);
    if (!a) continue;
    data.a[i] = joint_motion(j, data.S[i], *a) + data.cJ[i];
    if (p >= 0) data.a[i] += data.liMi[i].act_inv_motion(data.a[p]);
  }
}
}  // namespace

void forward_kinematics(const Model& model, Data& data, const VectorX& q) {
  kinematics_pass(model, data, q, nullptr, nullptr);
}

void forward_kinematics(const Model& model, Data& data, const VectorX& q, const VectorX& v) {
  kinematics_pass(model, data, q, &v, nullptr);
}

void forward_kinematics(const Model& model, Data& data, const VectorX& q, const VectorX& v,
                        const VectorX& a) {
  kinematics_pass(model, data, q, &v, &a);
}

}  // namespace alexcore
