// Per-joint kinematics. joint_calc gives the child pose in the joint frame and
// the motion subspace S (child frame); the inline functions below use S with
// the joint's block of v, specialised per joint type so that the algorithms'
// inner loops do fixed-size arithmetic only.
#pragma once

#include "alexcore/model.hpp"

namespace alexcore {

void joint_calc(const Joint& joint, const VectorX& q, SE3& M_J, Matrix6x& S);

// Joint velocity S v (child frame).
inline Motion joint_motion(const Joint& j, const Matrix6x& S, const VectorX& v) {
  Motion m = Motion::Zero();
  const int i = j.idx_v;
  switch (j.type) {
    case JointType::Fixed: break;
    case JointType::Revolute: m.tail<3>() = j.axis * v[i]; break;
    case JointType::Prismatic: m.head<3>() = j.axis * v[i]; break;
    case JointType::Universal:
      m.tail<3>() = S.col(0).tail<3>() * v[i] + j.axis2 * v[i + 1];
      break;
    case JointType::Spherical: m.tail<3>() = v.segment<3>(i); break;
    case JointType::FreeFlyer: m = v.segment<6>(i); break;
  }
  return m;
}

// Joint force S^T f, written into the joint's block of out (a v-sized vector or
// a column of an nv x nv matrix).
template <class Out>
inline void joint_project(const Joint& j, const Matrix6x& S, const Force& f, Out&& out) {
  const int i = j.idx_v;
  switch (j.type) {
    case JointType::Fixed: break;
    case JointType::Revolute: out[i] = j.axis.dot(f.tail<3>()); break;
    case JointType::Prismatic: out[i] = j.axis.dot(f.head<3>()); break;
    case JointType::Universal:
      out[i] = S.col(0).tail<3>().dot(f.tail<3>());
      out[i + 1] = j.axis2.dot(f.tail<3>());
      break;
    case JointType::Spherical: out.template segment<3>(i) = f.template tail<3>(); break;
    case JointType::FreeFlyer: out.template segment<6>(i) = f; break;
  }
}

// S_dot v in the child frame: nonzero only for the universal joint, whose
// first axis (S's first column) turns with the second rotation.
inline Motion joint_bias(const Joint& j, const Matrix6x& S, const VectorX& v) {
  Motion c = Motion::Zero();
  if (j.type == JointType::Universal)
    c.tail<3>() = -v[j.idx_v] * v[j.idx_v + 1] * j.axis2.cross(S.col(0).tail<3>());
  return c;
}

}  // namespace alexcore
