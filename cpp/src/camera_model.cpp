#include "alexcore/camera_model.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Cholesky>

#include "alexcore/model.hpp"

namespace alexcore {

bool CameraModel::operator==(const CameraModel& o) const {
  return width == o.width && height == o.height && fx == o.fx && fy == o.fy && cx == o.cx && cy == o.cy &&
         k1 == o.k1 && k2 == o.k2 && position == o.position && R == o.R;
}

void check_camera(const CameraModel& cam, const char* who) {
  const std::string w(who);
  if (!(cam.fx > 0.0) || !(cam.fy > 0.0) || !std::isfinite(cam.fx) || !std::isfinite(cam.fy))
    throw ModelError(w + ": fx and fy must be finite and > 0");
  if (!std::isfinite(cam.cx) || !std::isfinite(cam.cy) || !std::isfinite(cam.k1) || !std::isfinite(cam.k2) ||
      !cam.position.allFinite())
    throw ModelError(w + ": cx, cy, k1, k2 and the position must be finite");
  if (cam.width <= 0 || cam.height <= 0) throw ModelError(w + ": width and height must be > 0");
  if (!cam.R.allFinite() || (cam.R.transpose() * cam.R - Matrix3::Identity()).norm() > 1e-9 ||
      cam.R.determinant() < 0.0)
    throw ModelError(w + ": R must be a rotation matrix (columns = camera axes in capsule axes)");
}

bool in_image(const CameraModel& cam, const Vector2& uv) {
  return uv.x() >= 0.0 && uv.x() <= cam.width && uv.y() >= 0.0 && uv.y() <= cam.height;
}

Vector2 project(const CameraModel& cam, const Vector3& p, Eigen::Matrix<double, 2, 3>* J) {
  const Vector3 X = cam.R.transpose() * (p - cam.position);
  if (!(X.z() > 0.0)) {
    if (J) J->setConstant(std::numeric_limits<double>::quiet_NaN());
    return Vector2::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  const double iz = 1.0 / X.z(), x = X.x() * iz, y = X.y() * iz, r2 = x * x + y * y;
  const double s = 1.0 + cam.k1 * r2 + cam.k2 * r2 * r2;
  if (J) {
    const double ds = cam.k1 + 2.0 * cam.k2 * r2;  // d s / d r^2
    Eigen::Matrix2d D;                             // d(x_d, y_d) / d(x, y)
    D << s + 2.0 * x * x * ds, 2.0 * x * y * ds, 2.0 * x * y * ds, s + 2.0 * y * y * ds;
    Eigen::Matrix<double, 2, 3> P;                 // d(x, y) / dX
    P << iz, 0.0, -x * iz, 0.0, iz, -y * iz;
    *J = Eigen::DiagonalMatrix<double, 2>(cam.fx, cam.fy) * D * P * cam.R.transpose();
  }
  return Vector2(cam.fx * x * s + cam.cx, cam.fy * y * s + cam.cy);
}

MarkerPixels project_markers(const CameraModel& cam, const Markers& markers, const Matrix3& R, const Vector3& p) {
  MarkerPixels uv;
  for (int i = 0; i < 4; ++i) uv.row(i) = project(cam, p + R * markers[i]).transpose();
  return uv;
}

CanopyPose canopy_pose_from_pixels(const CameraModel& cam, const Markers& markers, const MarkerPixels& uv,
                                   const CanopyPose& initial, int max_iterations) {
  CanopyPose pose = initial;
  pose.converged = false;
  pose.iterations = 0;
  Eigen::Matrix<double, 8, 6> J;
  Eigen::Matrix<double, 8, 1> r;
  Eigen::Matrix<double, 2, 3> Jp;
  auto residual = [&](const Matrix3& R, const Vector3& p, bool jac) {
    for (int i = 0; i < 4; ++i) {
      const Vector3 Rm = R * markers[i];
      r.segment<2>(2 * i) = project(cam, p + Rm, jac ? &Jp : nullptr) - uv.row(i).transpose();
      if (jac) {
        J.block<2, 3>(2 * i, 0) = -Jp * R * skew(markers[i]);  // d/d(dtheta) of p + R Exp(dtheta) m
        J.block<2, 3>(2 * i, 3) = Jp;
      }
    }
    return r.allFinite();
  };
  if (!uv.allFinite() || !residual(pose.R, pose.p, true)) {
    pose.reprojection_px = std::numeric_limits<double>::quiet_NaN();
    return pose;
  }
  for (int it = 0; it < max_iterations; ++it) {
    pose.iterations = it + 1;
    const Eigen::Matrix<double, 6, 1> step = (J.transpose() * J).ldlt().solve(-J.transpose() * r);
    if (!step.allFinite()) break;
    pose.R = pose.R * exp3(step.head<3>());
    pose.p += step.tail<3>();
    if (!residual(pose.R, pose.p, true)) break;
    // Converged when the last step moved the pose by less than ~1e-12 (rad, m): the next
    // one is far below the 1e-9 the sensor model promises.
    if (step.head<3>().norm() < 1e-12 && step.tail<3>().norm() < 1e-12 * (1.0 + pose.p.norm())) {
      pose.converged = true;
      break;
    }
  }
  pose.reprojection_px = std::sqrt(r.squaredNorm() / 8.0);
  return pose;
}

}  // namespace alexcore
