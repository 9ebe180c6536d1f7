#include "alexcore/algorithms.hpp"

namespace alexcore {

namespace {
// Joint j's motion columns in the world frame (data.J) from its body-frame S
// and pose X. A rotational column (every joint type but the free and the
// prismatic one) has no linear part in the body frame, and the free joint's S
// is the identity: their columns skip act_motion's products with zero and
// come out the same to the bit.
void world_columns(const Joint& j, const SE3& X, const Matrix6x& S, Eigen::Matrix<double, 6, Eigen::Dynamic>& J) {
  const int c0 = j.idx_v;
  switch (j.type) {
    case JointType::FreeFlyer:
      J.block<3, 3>(0, c0) = X.R;
      J.block<3, 3>(3, c0).setZero();
      for (int c = 0; c < 3; ++c) {
        J.block<3, 1>(3, c0 + 3 + c) = X.R.col(c);
        J.block<3, 1>(0, c0 + 3 + c) = X.t.cross(X.R.col(c));
      }
      break;
    case JointType::Prismatic:
      for (int c = 0; c < j.nv; ++c) J.col(c0 + c) = X.act_motion(S.col(c));
      break;
    default:
      for (int c = 0; c < j.nv; ++c) {
        const Vector3 w = X.R * S.block<3, 1>(3, c);
        J.block<3, 1>(3, c0 + c) = w;
        J.block<3, 1>(0, c0 + c) = X.t.cross(w);
      }
  }
}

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
    world_columns(j, data.oMi[i], data.S[i], data.J);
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
