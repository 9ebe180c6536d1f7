// The sensors of the flying vehicle: the noise-free measurement function
// y = h(q, v, vdot) of a flight record's channels (gyro, accelerometer, AHRS,
// GPS, the camera's marker pixels and the relative motion derived from them).
// Noise, rates and dropouts are added in Python (alexcore.sensors); this part
// runs in the fit loop. Definitions: docs/sensors.md.
#pragma once

#include <string>
#include <vector>

#include "alexcore/camera_model.hpp"
#include "alexcore/model.hpp"

namespace alexcore {

struct SensorConfig {
  int capsule = 0, canopy = -1;                    // body indices (canopy -1: no video channels)
  Vector3 canopy_cg = Vector3::Zero();             // canopy CG in the canopy body frame
  Matrix3 canopy_axes = Matrix3::Identity();       // canopy axes in the canopy body frame
  Markers markers{};                               // canopy axes, from the canopy CG
  CameraModel camera;                              // calibrated: derives xm, ym, psi_rel from the pixels
  CameraModel camera_true;                         // the real one: makes the pixels
  Vector3 gyro_bias = Vector3::Zero(), accel_bias = Vector3::Zero();
  double xm_ref = 0.112, ym_ref = 0.0;             // trim offsets of p_rel
  Vector3 gps_origin = Vector3::Zero();             // world point GPS positions are measured from
};

// The channels of y, in this order:
// p q r ax ay az phi theta psi x_n y_e z_d vn ve vd xm ym psi_rel u1 v1 u2 v2 u3 v3 u4 v4
constexpr int kSensorChannels = 26;
const std::vector<std::string>& sensor_channel_names();
// The angle channels given in (-pi, pi] (phi, psi, psi_rel): records and the sensor model
// wrap them, so their differences are taken modulo 2 pi.
const std::vector<std::string>& wrapped_angle_channels();
bool is_wrapped_angle(int channel);

// Throws ModelError naming the field of a configuration the model cannot use.
void check_sensor_config(const Model& model, const SensorConfig& cfg);

// Noise-free measurement at one state (y: 26). Inputs are not checked (inner
// loop): check_sensor_config and check_configuration first. The video channels
// (xm .. v4) are NaN when a marker is behind the camera or outside the image,
// or when the pose fit does not converge.
void measure(const Model& model, Data& data, const SensorConfig& cfg, const VectorX& q, const VectorX& v,
             const VectorX& vdot, Eigen::Ref<VectorX> y);

// One row per sample (q: N x nq, v and vdot: N x nv); checks its inputs.
MatrixX measure_trajectory(const Model& model, const SensorConfig& cfg, const MatrixX& q, const MatrixX& v,
                           const MatrixX& vdot);

}  // namespace alexcore
