#include "alexcore/flight_simulator.hpp"

#include "alexcore/algorithms.hpp"
#include "alexcore/equilibrium.hpp"

namespace alexcore {

FlightOutputSimulator::FlightOutputSimulator(FlightRecordSetup setup) : s_(std::move(setup)) {
  if (!s_.system) throw ModelError("flight simulator: no system");
  const int np = static_cast<int>(s_.system->parameters.names.size());
  if (s_.parameters.size() != np) throw ModelError("flight simulator: parameter vector has the wrong size");
  for (int i : s_.fitted)
    if (i < 0 || i >= np) throw ModelError("flight simulator: fitted parameter index out of range");
  const int ny = static_cast<int>(sensor_channel_names().size());
  for (int c : s_.channels)
    if (c < 0 || c >= ny) throw ModelError("flight simulator: channel index out of range");
  check_sensor_config(s_.system->model, s_.sensors);
  s_.inputs.check();
}

State FlightOutputSimulator::initial_state(const VectorX& p) const {
  if (!s_.retrim) return s_.x0;
  const Model& m = s_.system->model;
  // Glide trim: the root's position and yaw held, its linear velocity, the
  // rest of its attitude and the internal geometry free.
  SteadyStateProblem pb;
  pb.q = s_.x0.q;
  pb.v = s_.x0.v;
  for (int i = 0; i < m.nv; ++i)
    if (i > 2 && i != 5) pb.free_q.push_back(i);
  pb.free_v = {0, 1, 2};
  pb.t = s_.t_out[0];
  pb.tol = 1e-8;
  pb.max_iterations = 60;
  const SteadyState st = solve_steady_state(*s_.system, p, s_.inputs, pb);
  return State{st.q, st.v, VectorX()};
}

namespace {
const std::pair<const char*, SensorParameter> kSensorParameterNames[] = {
      {"camera_misalignment.droll_deg", SensorParameter::CameraRoll},
      {"camera_misalignment.dpitch_deg", SensorParameter::CameraPitch},
      {"camera_misalignment.dyaw_deg", SensorParameter::CameraYaw},
      {"lens_distortion.k1", SensorParameter::K1}, {"lens_distortion.k2", SensorParameter::K2},
      {"imu_bias.gyro_x", SensorParameter::GyroX}, {"imu_bias.gyro_y", SensorParameter::GyroY},
      {"imu_bias.gyro_z", SensorParameter::GyroZ}, {"imu_bias.accel_x", SensorParameter::AccelX},
      {"imu_bias.accel_y", SensorParameter::AccelY}, {"imu_bias.accel_z", SensorParameter::AccelZ}};
}  // namespace

std::vector<std::string> sensor_parameter_names() {
  std::vector<std::string> out;
  for (const auto& [name, id] : kSensorParameterNames) out.push_back(name);
  return out;
}

SensorParameter sensor_parameter_from_name(const std::string& n) {
  for (const auto& [name, id] : kSensorParameterNames)
    if (n == name) return id;
  throw ModelError("unknown measurement parameter '" + n + "'");
}

namespace {
SensorConfig with_sensor_parameters(SensorConfig cfg, const std::vector<SensorParameter>& ids, const double* x) {
  Vector3 rpy = Vector3::Zero();
  for (size_t k = 0; k < ids.size(); ++k) {
    switch (ids[k]) {
      case SensorParameter::CameraRoll: rpy.x() = x[k] * M_PI / 180.0; break;
      case SensorParameter::CameraPitch: rpy.y() = x[k] * M_PI / 180.0; break;
      case SensorParameter::CameraYaw: rpy.z() = x[k] * M_PI / 180.0; break;
      case SensorParameter::K1: cfg.camera_true.k1 = x[k]; break;
      case SensorParameter::K2: cfg.camera_true.k2 = x[k]; break;
      case SensorParameter::GyroX: cfg.gyro_bias.x() = x[k]; break;
      case SensorParameter::GyroY: cfg.gyro_bias.y() = x[k]; break;
      case SensorParameter::GyroZ: cfg.gyro_bias.z() = x[k]; break;
      case SensorParameter::AccelX: cfg.accel_bias.x() = x[k]; break;
      case SensorParameter::AccelY: cfg.accel_bias.y() = x[k]; break;
      case SensorParameter::AccelZ: cfg.accel_bias.z() = x[k]; break;
    }
  }
  if (!rpy.isZero())
    cfg.camera_true.R = cfg.camera.R * (Eigen::AngleAxisd(rpy.z(), Vector3::UnitZ()) *
                                        Eigen::AngleAxisd(rpy.y(), Vector3::UnitY()) *
                                        Eigen::AngleAxisd(rpy.x(), Vector3::UnitX())).toRotationMatrix();
  return cfg;
}
}  // namespace

void FlightOutputSimulator::simulate(const VectorX& theta, MatrixX& Y) {
  if (theta.size() != n_parameters()) throw ModelError("flight simulator: theta has the wrong size");
  const int ns = static_cast<int>(s_.fitted.size());
  const VectorX theta_sys = theta.head(ns);
  if (!have_last_ || theta_sys != last_system_theta_) {
    VectorX p = s_.parameters;
    for (int k = 0; k < ns; ++k) p[s_.fitted[k]] = theta[k];
    have_last_ = false;
    last_ = alexcore::simulate(*s_.system, p, s_.inputs, initial_state(p), s_.t_out, s_.options);
    last_system_theta_ = theta_sys;
    have_last_ = true;
  }
  const SensorConfig cfg = with_sensor_parameters(s_.sensors, s_.sensor_parameters, theta.data() + ns);
  const MatrixX all = measure_trajectory(s_.system->model, cfg, last_.q, last_.v, last_.vdot);
  Y.resize(n_samples(), n_outputs());
  for (int c = 0; c < n_outputs(); ++c) Y.col(c) = all.col(s_.channels[c]);
}

std::unique_ptr<OutputSimulator> FlightOutputSimulator::clone() const {
  return std::make_unique<FlightOutputSimulator>(s_);
}

}  // namespace alexcore
