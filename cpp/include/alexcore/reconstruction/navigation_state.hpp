// Flight-path reconstruction: the navigation state of the capsule, its error
// state, and the data the filter reads. Attitude errors are rotation vectors in
// capsule axes (R = R_hat Exp(dtheta)); every other error is additive.
#pragma once

#include <string>
#include <vector>

#include "alexcore/spatial.hpp"

namespace alexcore {

using Vector2 = Eigen::Vector2d;

// Where each block lives in the error state (-1 when the block is not estimated).
struct StateLayout {
  int position = 0, velocity = 3, attitude = 6, gyro_bias = 9, accel_bias = 12;
  int gyro_scale = -1, accel_scale = -1;
  int wind = 15, airspeed = 17, heading_offset = 18;
  int size = 19;

  explicit StateLayout(bool scale_factors);
  // One name per error-state component ("x_n", ..., "phi", ..., "bias_p", ..., "wind_n", ...).
  std::vector<std::string> names() const;
};

struct NavigationState {
  Vector3 position = Vector3::Zero();   // NED [m]
  Vector3 velocity = Vector3::Zero();   // NED ground velocity [m/s]
  Quaternion attitude = Quaternion::Identity();  // capsule to NED
  Vector3 gyro_bias = Vector3::Zero();  // [rad/s]
  Vector3 accel_bias = Vector3::Zero(); // [m/s^2]
  Vector3 gyro_scale = Vector3::Zero(); // measured = (1 + scale) * true + bias
  Vector3 accel_scale = Vector3::Zero();
  Vector2 wind = Vector2::Zero();       // horizontal wind, N and E [m/s]
  double airspeed = 0.0;                // horizontal air-relative speed [m/s]
  double heading_offset = 0.0;          // air-relative course minus capsule heading [rad]
};

// x (+) dx and a (-) b on the state manifold.
NavigationState boxplus(const StateLayout& layout, const NavigationState& x, const VectorX& dx);
VectorX boxminus(const StateLayout& layout, const NavigationState& a, const NavigationState& b);

// Euler 3-2-1 (phi, theta, psi) from NED and back: R = Rz(psi) Ry(theta) Rx(phi).
Vector3 euler_from_quaternion(const Quaternion& q);
Quaternion quaternion_from_euler(const Vector3& euler);
// d(euler) / d(dtheta) for a capsule-axes rotation error: the inverse of the
// matrix that maps Euler rates to body rates.
Matrix3 euler_rate_jacobian(const Vector3& euler);

// Samples at a uniform rate, one row each; NaN marks a missing value.
struct FlightMeasurements {
  double dt = 0.02;   // [s]
  MatrixX gyro;       // N x 3: p q r [rad/s], capsule axes
  MatrixX accel;      // N x 3: specific force [m/s^2], capsule axes
  MatrixX attitude;   // N x 3: phi theta psi [rad] (AHRS)
  MatrixX position;   // N x 3: GPS x_n y_e z_d [m]
  MatrixX velocity;   // N x 3: GPS vn ve vd [m/s]
  int size() const { return static_cast<int>(gyro.rows()); }
};

// Noise and prior choices (1-sigma). Sensor noises are per sample; random
// walks are per sqrt(second).
struct ReconstructionOptions {
  bool estimate_scale_factors = false;
  Vector3 gravity = Vector3(0.0, 0.0, 9.81);
  Vector3 gyro_noise = Vector3::Constant(0.005);
  Vector3 accel_noise = Vector3::Constant(0.05);
  Vector3 attitude_noise = Vector3(0.005, 0.005, 0.01);
  Vector3 position_noise = Vector3(0.5, 0.5, 1.0);
  Vector3 velocity_noise = Vector3(0.1, 0.1, 0.15);
  double air_velocity_noise = 0.5;     // the flight assumption's horizontal misfit [m/s] ...
  double air_velocity_correlation_time = 1.0;  // ... correlated over this time [s]
  double innovation_gate = 6.0;  // reject a measurement beyond this many predicted sigmas (<= 0: none)
  double gyro_bias_walk = 1e-5, accel_bias_walk = 1e-4, scale_walk = 1e-5;
  double wind_walk = 0.02, airspeed_walk = 0.15, heading_offset_walk = 0.005;
  double gyro_bias_prior = 0.05, accel_bias_prior = 0.5, scale_prior = 0.05;
  double wind_prior = 10.0, airspeed_prior = 5.0, heading_offset_prior = 0.2;
};

// The measurement channels the filter compares with its prediction, in this order.
constexpr int kInnovationChannels = 11;
std::vector<std::string> innovation_names();  // x_n y_e z_d vn ve vd phi theta psi air_n air_e

}  // namespace alexcore
