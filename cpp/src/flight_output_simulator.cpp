#include "alexcore/flight_output_simulator.hpp"

#include "alexcore/algorithms.hpp"
#include "alexcore/equilibrium.hpp"

#include <algorithm>
#include <cmath>

#include "alexcore/parallel.hpp"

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
  // Retrims start from a trimmed state: a few iterations converge, many mean no trim.
  const SteadyState st = glide_trim(*s_.system, p, s_.inputs, s_.x0.q, s_.x0.v, s_.t_out[0], 60);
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
  bool camera = false;  // a fitted angle sets the true camera, also at zero (else the model jumps there)
  for (size_t k = 0; k < ids.size(); ++k) {
    switch (ids[k]) {
      case SensorParameter::CameraRoll: rpy.x() = x[k] * M_PI / 180.0; camera = true; break;
      case SensorParameter::CameraPitch: rpy.y() = x[k] * M_PI / 180.0; camera = true; break;
      case SensorParameter::CameraYaw: rpy.z() = x[k] * M_PI / 180.0; camera = true; break;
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
  if (camera)
    cfg.camera_true.R = cfg.camera.R * (Eigen::AngleAxisd(rpy.z(), Vector3::UnitZ()) *
                                        Eigen::AngleAxisd(rpy.y(), Vector3::UnitY()) *
                                        Eigen::AngleAxisd(rpy.x(), Vector3::UnitX())).toRotationMatrix();
  return cfg;
}
}  // namespace

namespace {
// System parameters as the simulator sees them.
VectorX system_parameters(const FlightRecordSetup& s, const VectorX& theta) {
  VectorX p = s.parameters;
  for (size_t k = 0; k < s.fitted.size(); ++k) p[s.fitted[k]] = theta[static_cast<int>(k)];
  return p;
}
// (a - b) / h per entry; angles that wrapped between a and b unwrapped.
MatrixX quotient(const MatrixX& a, const MatrixX& b, double h) {
  return (a - b).unaryExpr([](double d) { return std::abs(d) > M_PI ? std::remainder(d, 2.0 * M_PI) : d; }) / h;
}
}  // namespace

VectorX FlightOutputSimulator::system_parameters(const VectorX& theta) const {
  return alexcore::system_parameters(s_, theta);
}

SensorConfig FlightOutputSimulator::sensor_config(const VectorX& theta) const {
  return with_sensor_parameters(s_.sensors, s_.sensor_parameters, theta.data() + s_.fitted.size());
}

void FlightOutputSimulator::simulate(const VectorX& theta, MatrixX& Y) {
  if (theta.size() != n_parameters()) throw ModelError("flight simulator: theta has the wrong size");
  const int ns = static_cast<int>(s_.fitted.size());
  const VectorX theta_sys = theta.head(ns);
  if (!have_last_ || theta_sys != last_system_theta_) {
    const VectorX p = system_parameters(theta);
    have_last_ = false;
    last_ = alexcore::simulate(*s_.system, p, s_.inputs, initial_state(p), s_.t_out, s_.options);
    last_system_theta_ = theta_sys;
    have_last_ = true;
  }
  const SensorConfig cfg = sensor_config(theta);
  Y = select_channels(measure_trajectory(s_.system->model, cfg, last_.q, last_.v, last_.vdot));
}

MatrixX FlightOutputSimulator::select_channels(const MatrixX& all) const {
  MatrixX out(n_samples(), n_outputs());
  for (int c = 0; c < n_outputs(); ++c) out.col(c) = all.col(s_.channels[c]);
  return out;
}

State FlightOutputSimulator::initial_state_sensitivity(const VectorX& p, int i, double scale) const {
  if (!s_.retrim) return State{};
  // The trim converges to 1e-8: a step of 1e-4 keeps its noise at ~1e-4 of the derivative.
  const double h = 1e-4 * scale;
  VectorX pp = p, pm = p;
  pp[i] += h;
  pm[i] -= h;
  const State a = initial_state(pp), b = initial_state(pm);
  return State{(a.q - b.q) / (2 * h), (a.v - b.v) / (2 * h), VectorX()};
}

bool FlightOutputSimulator::sensitivities(const VectorX& theta, MatrixX& Y, std::vector<MatrixX>& dY) {
  if (!s_.idas_sensitivities) return false;
  if (theta.size() != n_parameters()) throw ModelError("flight simulator: theta has the wrong size");
  const int ns = static_cast<int>(s_.fitted.size());
  const VectorX p = system_parameters(theta);
  const Model& m = s_.system->model;
  const SensorConfig cfg = sensor_config(theta);
  dY.assign(n_parameters(), MatrixX());

  // The system parameters dealt out over the threads, one IDAS run each.
  const int nt = std::max(1, std::min(s_.sensitivity_threads, ns));
  std::vector<Trajectory> runs(nt);
  std::vector<MatrixX> measured(nt);  // all channels of each run
  std::vector<char> failed(nt, 0);
  parallel_for(nt, [&](int g) {
    try {
      // Scales from the base values (a fit's start), not from theta, which may pass near 0.
      SensitivityRequest req;
      std::vector<int> ks;
      for (int k = g; k < ns; k += nt) {
        ks.push_back(k);
        req.parameters.push_back(s_.fitted[k]);
        req.scales.push_back(parameter_scale(s_.parameters[s_.fitted[k]]));
        if (s_.retrim) req.initial.push_back(initial_state_sensitivity(p, s_.fitted[k], req.scales.back()));
      }
      runs[g] = alexcore::simulate(*s_.system, p, s_.inputs, initial_state(p), s_.t_out, s_.options, &req);
      const Trajectory& tr = runs[g];
      measured[g] = measure_trajectory(m, cfg, tr.q, tr.v, tr.vdot);
      for (size_t j = 0; j < ks.size(); ++j) {
        // The sensor model is smooth and cheap: one directional difference along the state's sensitivity.
        const TrajectorySensitivity& d = tr.sensitivities[j];
        const double h = 1e-6 * req.scales[j];
        dY[ks[j]] = select_channels(
            quotient(measure_trajectory(m, cfg, tr.q + h * d.q, tr.v + h * d.v, tr.vdot + h * d.vdot), measured[g], h));
      }
    } catch (const SimulationError&) {
      failed[g] = 1;  // the sensitivity corrector failed where the plain run may not: the estimator differences instead
    }
  });
  have_last_ = false;
  if (std::any_of(failed.begin(), failed.end(), [](char f) { return f != 0; })) return false;
  last_ = std::move(runs[0]);
  last_.sensitivities.clear();
  last_system_theta_ = theta.head(ns);
  have_last_ = true;

  const MatrixX& all = measured[0];
  Y = select_channels(all);
  for (size_t k = 0; k < s_.sensor_parameters.size(); ++k) {
    // An absolute step: the measurement parameters are of order 1 in their units (deg, rad/s, m/s^2)
    // and the sensor model is algebraic, while |x| collapses for a bias near 0.
    VectorX x = theta.tail(theta.size() - ns);
    const double h = 1e-6;
    x[static_cast<int>(k)] += h;
    const SensorConfig c2 = with_sensor_parameters(s_.sensors, s_.sensor_parameters, x.data());
    dY[ns + k] = select_channels(quotient(measure_trajectory(m, c2, last_.q, last_.v, last_.vdot), all, h));
  }
  return true;
}

std::unique_ptr<OutputSimulator> FlightOutputSimulator::clone() const {
  return std::make_unique<FlightOutputSimulator>(s_);
}

}  // namespace alexcore
