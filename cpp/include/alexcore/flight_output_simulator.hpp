// One flight record as the estimator sees it: the parameters being fitted ->
// trim at the record's first commands -> the DAE along the record's inputs ->
// the sensor model -> the record's channels. All in C++: no Python in the
// fit's inner loop.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "alexcore/dae.hpp"
#include "alexcore/estimation/output_simulator.hpp"
#include "alexcore/sensors.hpp"

namespace alexcore {

// Measurement-side parameters a fit may add after the system parameters:
// the camera's misalignment (R_true = R_cal Rz(yaw) Ry(pitch) Rx(roll),
// degrees), the true lens distortion and the IMU biases.
enum class SensorParameter { CameraRoll, CameraPitch, CameraYaw, K1, K2, GyroX, GyroY, GyroZ, AccelX, AccelY, AccelZ };
SensorParameter sensor_parameter_from_name(const std::string& name);
std::vector<std::string> sensor_parameter_names();

struct FlightRecordSetup {
  std::shared_ptr<const System> system;
  VectorX parameters;           // all parameter values; the fitted ones are overwritten
  std::vector<int> fitted;      // indices into parameters, in theta order
  InputTable inputs;            // commands (and gusts) along the record
  State x0;                     // initial state (a trim); the guess when retrim is on
  bool retrim = true;           // re-solve the glide trim for every trial theta
  VectorX t_out;                // the record's sample times
  SensorConfig sensors;
  std::vector<int> channels;    // indices into sensor_channel_names()
  SimulationOptions options;
  std::vector<SensorParameter> sensor_parameters;  // theta entries after the fitted system parameters
  // The Jacobian from IDAS forward sensitivities (sensitivities() below)
  // instead of the estimator's finite differences (docs/estimation.md).
  bool idas_sensitivities = false;
  int sensitivity_threads = 1;  // the fitted system parameters dealt out over this many IDAS runs
};

class FlightOutputSimulator : public OutputSimulator {
 public:
  explicit FlightOutputSimulator(FlightRecordSetup setup);
  int n_parameters() const override { return static_cast<int>(s_.fitted.size() + s_.sensor_parameters.size()); }
  int n_samples() const override { return static_cast<int>(s_.t_out.size()); }
  int n_outputs() const override { return static_cast<int>(s_.channels.size()); }
  void simulate(const VectorX& theta, MatrixX& Y) override;
  // With idas_sensitivities: dY/dtheta from IDAS forward sensitivities of the
  // trajectory (the trim's dependence on theta by central differences),
  // carried through the sensor model by directional differences; sensor
  // parameters by differences of the sensor model alone. Returns false
  // (the estimator then differences) when off or when the run fails.
  bool sensitivities(const VectorX& theta, MatrixX& Y, std::vector<MatrixX>& dY) override;
  std::unique_ptr<OutputSimulator> clone() const override;
  // The trajectory of the last simulate (for reports and plots).
  const Trajectory& last_trajectory() const { return last_; }
  // Initial state for theta: the trim (if retrim) or x0.
  State initial_state(const VectorX& p) const;
  // d initial_state / d p[i] (central differences of the trim, steps relative to the parameter's
  // scale; empty without retrim).
  State initial_state_sensitivity(const VectorX& p, int i, double scale) const;
  // What theta means: all system parameters with the fitted ones set, and the
  // sensor model with the measurement-side ones set.
  VectorX system_parameters(const VectorX& theta) const;
  SensorConfig sensor_config(const VectorX& theta) const;
  MatrixX select_channels(const MatrixX& all) const;  // the record's channels of all sensor channels
  const FlightRecordSetup& setup() const { return s_; }

 private:
  FlightRecordSetup s_;
  Trajectory last_;
  VectorX last_system_theta_;  // the system part of theta that made last_ (measurement-only trials reuse it)
  bool have_last_ = false;
};

}  // namespace alexcore
