#include "alexcore/algorithms.hpp"

namespace alexcore {

void forward_kinematics(const Model& model, Data& data, const VectorX& q) {
  SE3 MJ;
  for (int i = 0; i < model.nbodies(); ++i) {
    const Joint& j = model.joints[i];
    joint_calc(j, q, MJ, data.S[i]);
    data.liMi[i] = j.placement * MJ;
    data.oMi[i] = j.parent < 0 ? data.liMi[i] : data.oMi[j.parent] * data.liMi[i];
  }
}

void forward_kinematics(const Model& model, Data& data, const VectorX& q, const VectorX& v) {
  forward_kinematics(model, data, q);
  for (int i = 0; i < model.nbodies(); ++i) {
    const Joint& j = model.joints[i];
    const Motion vJ = data.S[i] * v.segment(j.idx_v, j.nv);
    data.v[i] = j.parent < 0 ? vJ : Motion(data.liMi[i].act_inv_motion(data.v[j.parent]) + vJ);
  }
}

void forward_kinematics(const Model& model, Data& data, const VectorX& q, const VectorX& v,
                        const VectorX& a) {
  rnea(model, data, q, v, a);  // its forward pass is this one; the forces it adds are not read here
}

}  // namespace alexcore
