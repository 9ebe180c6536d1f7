// The capsule camera (pinhole with radial distortion, as a record's JSON
// states it) and the canopy pose from the four tracked markers (planar PnP by
// Gauss-Newton on the pixel residual). See docs/sensors.md and docs/video.md.
#pragma once

#include <array>

#include "alexcore/spatial.hpp"

namespace alexcore {

using Vector2 = Eigen::Vector2d;

struct CameraModel {
  int width = 640, height = 480;
  double fx = 420.0, fy = 420.0, cx = 320.0, cy = 240.0, k1 = 0.0, k2 = 0.0;
  Vector3 position = Vector3::Zero();    // camera centre in capsule axes from the capsule CG
  Matrix3 R = Matrix3::Identity();       // columns = camera axes in capsule axes
  bool operator==(const CameraModel& o) const;
};

// Throws ModelError naming `who` for a camera that cannot project (fx, fy <= 0,
// R not a rotation, non-finite numbers).
void check_camera(const CameraModel& cam, const char* who);

bool in_image(const CameraModel& cam, const Vector2& uv);

// Pixel of a point in capsule axes: X = R^T (p - c), x = X/Z, y = Y/Z,
// x_d = x (1 + k1 r^2 + k2 r^4), u = fx x_d + cx. NaN when Z <= 0 (behind the camera).
// With J, also d(u, v)/d(p) (2 x 3).
Vector2 project(const CameraModel& cam, const Vector3& p, Eigen::Matrix<double, 2, 3>* J = nullptr);

using Markers = std::array<Vector3, 4>;        // canopy axes, from the canopy CG
using MarkerPixels = Eigen::Matrix<double, 4, 2>;

// A canopy pose in capsule axes: a marker m is at p + R m.
struct CanopyPose {
  Matrix3 R = Matrix3::Identity();   // canopy axes -> capsule axes
  Vector3 p = Vector3::Zero();       // canopy CG from the capsule CG
  double reprojection_px = 0.0;      // RMS over the 8 pixel coordinates
  int iterations = 0;
  bool converged = false;
};

MarkerPixels project_markers(const CameraModel& cam, const Markers& markers, const Matrix3& R, const Vector3& p);

// The pose whose projection best fits the pixels (least squares over the 8
// coordinates, the maximum-likelihood pose under pixel noise), by
// Gauss-Newton from `initial` (R <- R Exp(dtheta), p <- p + dp): a few
// iterations when the pixels fit a pose exactly, tens when a camera-model
// error leaves px of residual (linear convergence). The planar target has a
// second, mirrored local minimum; start near the right one.
CanopyPose canopy_pose_from_pixels(const CameraModel& cam, const Markers& markers, const MarkerPixels& uv,
                                   const CanopyPose& initial, int max_iterations = 100);

}  // namespace alexcore
