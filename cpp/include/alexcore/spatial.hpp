// Spatial algebra in Pinocchio's conventions: a motion is [linear; angular],
// a force is [force; torque], both expressed in a body frame at its origin.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace alexcore {

using Vector3 = Eigen::Vector3d;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix3 = Eigen::Matrix3d;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using VectorX = Eigen::VectorXd;
using MatrixX = Eigen::MatrixXd;
using Quaternion = Eigen::Quaterniond;
// A joint's motion subspace: 6 x nv with nv <= 6, stored without heap allocation.
using Matrix6x = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 6>;

using Motion = Vector6;
using Force = Vector6;

inline Matrix3 skew(const Vector3& w) {
  Matrix3 S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

// Rigid transform: a point p in the child frame is R p + t in the parent frame.
struct SE3 {
  Matrix3 R = Matrix3::Identity();
  Vector3 t = Vector3::Zero();

  SE3() = default;
  SE3(const Matrix3& R_, const Vector3& t_) : R(R_), t(t_) {}

  SE3 operator*(const SE3& b) const { return SE3(R * b.R, R * b.t + t); }
  SE3 inverse() const { return SE3(R.transpose(), -R.transpose() * t); }
  Vector3 act_point(const Vector3& p) const { return R * p + t; }

  // Child-frame motion to parent frame.
  Motion act_motion(const Motion& m) const {
    Motion out;
    out.tail<3>() = R * m.tail<3>();
    out.head<3>() = R * m.head<3>() + t.cross(out.tail<3>());
    return out;
  }
  // Parent-frame motion to child frame.
  Motion act_inv_motion(const Motion& m) const {
    Motion out;
    out.tail<3>() = R.transpose() * m.tail<3>();
    out.head<3>() = R.transpose() * (m.head<3>() - t.cross(m.tail<3>()));
    return out;
  }
  // Child-frame force to parent frame.
  Force act_force(const Force& f) const {
    Force out;
    out.head<3>() = R * f.head<3>();
    out.tail<3>() = R * f.tail<3>() + t.cross(out.head<3>());
    return out;
  }
  // Parent-frame force to child frame.
  Force act_inv_force(const Force& f) const {
    Force out;
    out.head<3>() = R.transpose() * f.head<3>();
    out.tail<3>() = R.transpose() * (f.tail<3>() - t.cross(f.head<3>()));
    return out;
  }
  // A child-frame spatial inertia matrix (6x6, symmetric) seen in the parent
  // frame: F Y F^T with F the matrix of act_force (spatial.cpp).
  Matrix6 act_inertia(const Matrix6& Y) const;
  // 6x6 matrix of act_motion.
  Matrix6 action() const {
    Matrix6 X = Matrix6::Zero();
    X.topLeftCorner<3, 3>() = R;
    X.topRightCorner<3, 3>() = skew(t) * R;
    X.bottomRightCorner<3, 3>() = R;
    return X;
  }
};

// Motion cross motion: v x m.
inline Motion cross_motion(const Motion& v, const Motion& m) {
  Motion out;
  out.head<3>() = v.tail<3>().cross(m.head<3>()) + v.head<3>().cross(m.tail<3>());
  out.tail<3>() = v.tail<3>().cross(m.tail<3>());
  return out;
}
// Motion cross force: v x* f.
inline Force cross_force(const Motion& v, const Force& f) {
  Force out;
  out.head<3>() = v.tail<3>().cross(f.head<3>());
  out.tail<3>() = v.tail<3>().cross(f.tail<3>()) + v.head<3>().cross(f.head<3>());
  return out;
}

// Rigid-body inertia: mass, centre of mass and rotational inertia about the
// centre of mass, all in the body frame.
struct Inertia {
  double mass = 0.0;
  Vector3 com = Vector3::Zero();
  Matrix3 I_com = Matrix3::Zero();

  Force operator*(const Motion& v) const {
    Force f;
    f.head<3>() = mass * (v.head<3>() - com.cross(v.tail<3>()));
    f.tail<3>() = I_com * v.tail<3>() + com.cross(f.head<3>());
    return f;
  }
  Matrix6 matrix() const {
    Matrix6 M;
    const Matrix3 C = skew(com);
    M.topLeftCorner<3, 3>() = mass * Matrix3::Identity();
    M.topRightCorner<3, 3>() = -mass * C;
    M.bottomLeftCorner<3, 3>() = mass * C;
    M.bottomRightCorner<3, 3>() = I_com - mass * C * C;
    return M;
  }
  // The same body seen from the parent frame of X.
  Inertia transformed(const SE3& X) const {
    Inertia out;
    out.mass = mass;
    out.com = X.act_point(com);
    out.I_com = X.R * I_com * X.R.transpose();
    return out;
  }
  double kinetic_energy(const Motion& v) const { return 0.5 * v.dot((*this) * v); }
  // Both bodies as one rigid body (same frame): masses add, the centre of
  // mass is their mean, the rotational inertias add by the parallel-axis rule.
  Inertia& operator+=(const Inertia& o) {
    const double m = mass + o.mass;
    const Vector3 c = (mass * com + o.mass * o.com) / m;
    const Vector3 d1 = com - c, d2 = o.com - c;
    I_com += o.I_com + mass * (d1.squaredNorm() * Matrix3::Identity() - d1 * d1.transpose()) +
             o.mass * (d2.squaredNorm() * Matrix3::Identity() - d2 * d2.transpose());
    mass = m;
    com = c;
    return *this;
  }
};

// Exponential and logarithm maps of SO(3) and SE(3), as Pinocchio defines them.
Matrix3 exp3(const Vector3& w);
Vector3 log3(const Matrix3& R);
SE3 exp6(const Motion& nu);
Motion log6(const SE3& M);

}  // namespace alexcore
