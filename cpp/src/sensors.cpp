#include "alexcore/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "alexcore/algorithms.hpp"
#include "alexcore/reconstruction/navigation_state.hpp"

namespace alexcore {

const std::vector<std::string>& sensor_channel_names() {
  static const std::vector<std::string> names = {
      "p",  "q",  "r",  "ax", "ay", "az", "phi", "theta", "psi", "x_n", "y_e", "z_d", "vn",
      "ve", "vd", "xm", "ym", "psi_rel", "u1", "v1", "u2", "v2", "u3", "v3", "u4", "v4"};
  return names;
}

const std::vector<std::string>& wrapped_angle_channels() {
  static const std::vector<std::string> names = {"phi", "psi", "psi_rel"};
  return names;
}

bool is_wrapped_angle(int channel) {
  const std::vector<std::string>& w = wrapped_angle_channels();
  return std::find(w.begin(), w.end(), sensor_channel_names()[channel]) != w.end();
}

void check_sensor_config(const Model& model, const SensorConfig& cfg) {
  if (cfg.capsule < 0 || cfg.capsule >= model.nbodies())
    throw ModelError("sensor config: capsule body index " + std::to_string(cfg.capsule) + " out of range");
  if (cfg.canopy < -1 || cfg.canopy >= model.nbodies() || cfg.canopy == cfg.capsule)
    throw ModelError("sensor config: canopy body index " + std::to_string(cfg.canopy) +
                     " out of range (-1: none; not the capsule)");
  if (!cfg.canopy_cg.allFinite() || !cfg.gyro_bias.allFinite() || !cfg.accel_bias.allFinite() ||
      !cfg.gps_origin.allFinite() || !std::isfinite(cfg.xm_ref) || !std::isfinite(cfg.ym_ref))
    throw ModelError("sensor config: canopy_cg, biases, gps_origin, xm_ref and ym_ref must be finite");
  if ((cfg.canopy_axes.transpose() * cfg.canopy_axes - Matrix3::Identity()).norm() > 1e-9 ||
      cfg.canopy_axes.determinant() < 0.0)
    throw ModelError("sensor config: canopy_axes must be a rotation matrix");
  for (const Vector3& m : cfg.markers)
    if (!m.allFinite()) throw ModelError("sensor config: markers must be finite");
  check_camera(cfg.camera, "sensor config: camera");
  check_camera(cfg.camera_true, "sensor config: camera_true");
}

void measure(const Model& model, Data& data, const SensorConfig& cfg, const VectorX& q, const VectorX& v,
             const VectorX& vdot, Eigen::Ref<VectorX> y) {
  forward_kinematics(model, data, q, v, vdot);
  const SE3& X_cap = data.oMi[cfg.capsule];
  const Matrix3& R_cap = X_cap.R;
  const Vector3& cg = model.bodies[cfg.capsule].inertia.com;
  const Vector3 p_cap = X_cap.act_point(cg);

  y.segment<3>(0) = data.v[cfg.capsule].tail<3>() + cfg.gyro_bias;
  y.segment<3>(3) = R_cap.transpose() * (point_acceleration(data, cfg.capsule, cg) - model.gravity) + cfg.accel_bias;
  y.segment<3>(6) = euler_from_quaternion(Quaternion(R_cap));
  y.segment<3>(9) = p_cap - cfg.gps_origin;
  y.segment<3>(12) = point_velocity(data, cfg.capsule, cg);
  y.segment<11>(15).setConstant(std::numeric_limits<double>::quiet_NaN());
  if (cfg.canopy < 0) return;

  // The canopy pose in capsule axes (from the capsule CG), and what the real camera sees of it.
  const SE3& X_can = data.oMi[cfg.canopy];
  CanopyPose pose;
  pose.R = R_cap.transpose() * X_can.R * cfg.canopy_axes;
  pose.p = R_cap.transpose() * (X_can.act_point(cfg.canopy_cg) - p_cap);
  // A marker outside the image (or behind the camera) is not seen, and the tracker needs all four.
  const MarkerPixels uv = project_markers(cfg.camera_true, cfg.markers, pose.R, pose.p);
  for (int i = 0; i < 4; ++i)
    if (!in_image(cfg.camera_true, uv.row(i).transpose())) return;
  for (int i = 0; i < 4; ++i) y.segment<2>(18 + 2 * i) = uv.row(i).transpose();
  // A tracker derives the pose from the pixels with the calibrated camera; when that
  // is the real one, the fit returns the true pose, so it is skipped.
  if (!(cfg.camera == cfg.camera_true)) {
    pose = canopy_pose_from_pixels(cfg.camera, cfg.markers, uv, pose);
    if (!pose.converged) return;
  }
  y(15) = pose.p.x() - cfg.xm_ref;
  y(16) = pose.p.y() - cfg.ym_ref;
  y(17) = std::atan2(pose.R(1, 0), pose.R(0, 0));
}

MatrixX measure_trajectory(const Model& model, const SensorConfig& cfg, const MatrixX& q, const MatrixX& v,
                           const MatrixX& vdot) {
  check_sensor_config(model, cfg);
  const Eigen::Index n = q.rows();
  if (q.cols() != model.nq || v.rows() != n || v.cols() != model.nv || vdot.rows() != n || vdot.cols() != model.nv)
    throw ModelError("measure_trajectory: q must be N x nq (" + std::to_string(model.nq) + "), v and vdot N x nv (" +
                     std::to_string(model.nv) + "); got q " + std::to_string(q.rows()) + " x " +
                     std::to_string(q.cols()) + ", v " + std::to_string(v.rows()) + " x " + std::to_string(v.cols()) +
                     ", vdot " + std::to_string(vdot.rows()) + " x " + std::to_string(vdot.cols()));
  Data data(model);
  MatrixX Y(n, kSensorChannels);
  VectorX qi, vi, ai, yi(kSensorChannels);
  for (Eigen::Index k = 0; k < n; ++k) {
    qi = q.row(k).transpose();
    vi = v.row(k).transpose();
    ai = vdot.row(k).transpose();
    if (!qi.allFinite() || !vi.allFinite() || !ai.allFinite())
      throw ModelError("measure_trajectory: sample " + std::to_string(k) + " of q, v or vdot is not finite");
    // An integrated trajectory keeps unit quaternions only to the integrator's
    // tolerance (1.3e-6 seen on a fit's trial step): measure on the unit ones,
    // reject only what no integrator gives.
    try {
      check_configuration(model, qi, 1e-3);
    } catch (const ModelError& e) {
      throw ModelError("measure_trajectory: sample " + std::to_string(k) + ": " + e.what());
    }
    qi = normalize(model, qi);
    measure(model, data, cfg, qi, vi, ai, yi);
    Y.row(k) = yi.transpose();
  }
  return Y;
}

}  // namespace alexcore
