#include "alexcore/joint.hpp"

namespace alexcore {

namespace {
Matrix3 quat_rotation(const VectorX& q, int i) {
  return Eigen::Map<const Quaternion>(q.data() + i).normalized().toRotationMatrix();
}
}  // namespace

void joint_calc(const Joint& j, const VectorX& q, SE3& M, Matrix6x& S) {
  const int i = j.idx_q;
  S.setZero(6, j.nv);
  switch (j.type) {
    case JointType::Fixed:
      M = SE3();
      break;
    case JointType::Revolute:
      M = SE3(Eigen::AngleAxisd(q[i], j.axis).toRotationMatrix(), Vector3::Zero());
      S.block<3, 1>(3, 0) = j.axis;
      break;
    case JointType::Prismatic:
      M = SE3(Matrix3::Identity(), j.axis * q[i]);
      S.block<3, 1>(0, 0) = j.axis;
      break;
    case JointType::Universal: {
      const Matrix3 Rb = Eigen::AngleAxisd(q[i + 1], j.axis2).toRotationMatrix();
      M = SE3(Eigen::AngleAxisd(q[i], j.axis).toRotationMatrix() * Rb, Vector3::Zero());
      S.block<3, 1>(3, 0) = Rb.transpose() * j.axis;
      S.block<3, 1>(3, 1) = j.axis2;
      break;
    }
    case JointType::Spherical:
      M = SE3(quat_rotation(q, i), Vector3::Zero());
      S.bottomRows<3>().setIdentity();
      break;
    case JointType::FreeFlyer:
      M = SE3(quat_rotation(q, i + 3), q.segment<3>(i));
      S.setIdentity(6, 6);
      break;
  }
}

}  // namespace alexcore
