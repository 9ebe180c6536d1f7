#include "alexcore/spatial.hpp"

#include <algorithm>
#include <cmath>

namespace alexcore {

Matrix3 exp3(const Vector3& w) {
  const double th2 = w.squaredNorm();
  const double th = std::sqrt(th2);
  const Matrix3 W = skew(w);
  double a, b;  // sin(th)/th, (1 - cos(th))/th^2
  if (th < 1e-4) {
    a = 1.0 - th2 / 6.0;
    b = 0.5 - th2 / 24.0;
  } else {
    a = std::sin(th) / th;
    b = (1.0 - std::cos(th)) / th2;
  }
  return Matrix3::Identity() + a * W + b * W * W;
}

Vector3 log3(const Matrix3& R) {
  const double c = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  const double th = std::acos(c);
  const Vector3 axis_sin(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // 2 sin(th) n
  if (th < 1e-4) return 0.5 * (1.0 + th * th / 6.0) * axis_sin;
  if (M_PI - th > 1e-4) return th / (2.0 * std::sin(th)) * axis_sin;
  // Near pi: the axis from the diagonal of R = 2 n n^T - I (+ small terms).
  Vector3 n;
  for (int i = 0; i < 3; ++i) n[i] = std::sqrt(std::max(0.0, (R(i, i) - c) / (1.0 - c)));
  int k = 0;
  n.maxCoeff(&k);
  for (int i = 0; i < 3; ++i)
    if (i != k) n[i] = (R(k, i) + R(i, k)) / (2.0 * (1.0 - c) * n[k]);
  if (n.dot(axis_sin) < 0.0) n = -n;
  return th * n.normalized();
}

// With Y = [A B; B^T C] and F = [R 0; T R R], T = skew(t), and A', B', C' the
// blocks rotated (R A R^T ...): F Y F^T = [A', B' - A' T; T A' + B'^T,
// C' + T B' - B'^T T - T A' T]. About half the work of two 6x6 products.
Matrix6 SE3::act_inertia(const Matrix6& Y) const {
  const Matrix3 A = R * Y.topLeftCorner<3, 3>() * R.transpose();
  const Matrix3 B = R * Y.topRightCorner<3, 3>() * R.transpose();
  const Matrix3 C = R * Y.bottomRightCorner<3, 3>() * R.transpose();
  const Matrix3 T = skew(t);
  const Matrix3 AT = A * T;
  const Matrix3 TB = T * B;
  Matrix6 out;
  out.topLeftCorner<3, 3>() = A;
  out.topRightCorner<3, 3>() = B - AT;
  out.bottomLeftCorner<3, 3>() = out.topRightCorner<3, 3>().transpose();
  out.bottomRightCorner<3, 3>() = C + TB + TB.transpose() - T * AT;
  return out;
}

// V(w) of the SE(3) exponential: t = V v.
static Matrix3 left_jacobian(const Vector3& w) {
  const double th2 = w.squaredNorm();
  const double th = std::sqrt(th2);
  const Matrix3 W = skew(w);
  double b, c;  // (1 - cos th)/th^2, (th - sin th)/th^3
  if (th < 1e-4) {
    b = 0.5 - th2 / 24.0;
    c = 1.0 / 6.0 - th2 / 120.0;
  } else {
    b = (1.0 - std::cos(th)) / th2;
    c = (th - std::sin(th)) / (th2 * th);
  }
  return Matrix3::Identity() + b * W + c * W * W;
}

SE3 exp6(const Motion& nu) {
  const Vector3 w = nu.tail<3>();
  return SE3(exp3(w), left_jacobian(w) * nu.head<3>());
}

Motion log6(const SE3& M) {
  const Vector3 w = log3(M.R);
  const double th2 = w.squaredNorm();
  const double th = std::sqrt(th2);
  const Matrix3 W = skew(w);
  double d;  // coefficient of W^2 in V^-1
  if (th < 1e-4)
    d = 1.0 / 12.0 + th2 / 720.0;
  else
    d = (1.0 - th * std::sin(th) / (2.0 * (1.0 - std::cos(th)))) / th2;
  const Matrix3 Vinv = Matrix3::Identity() - 0.5 * W + d * W * W;
  Motion out;
  out.head<3>() = Vinv * M.t;
  out.tail<3>() = w;
  return out;
}

}  // namespace alexcore
