// Flight-path reconstruction (data compatibility check): the EKF forward pass
// and the RTS smoother, reported as arrays per sample.
#pragma once

#include <string>
#include <vector>

#include "alexcore/reconstruction/ekf.hpp"

namespace alexcore {

struct FlightPathReconstruction {
  std::vector<std::string> state_names;       // StateLayout::names()
  MatrixX state;       // N x nstate: smoothed values; attitude as Euler phi theta psi
  MatrixX state_std;   // N x nstate: smoothed 1-sigma; attitude as Euler-angle sigmas
  MatrixX middle_cov;  // nstate x nstate: smoothed error-state covariance at the middle sample
                       // (attitude block in capsule-axes rotation errors)
  MatrixX gyro, accel; // N x 3: IMU corrected with the smoothed biases and scale factors
  std::vector<std::string> innovation_names;  // innovation_names()
  MatrixX innovation, innovation_std;          // forward-pass innovations
  Eigen::MatrixXi rejected;                    // 1 where the innovation failed the gate
};

FlightPathReconstruction reconstruct_flight_path(const FlightMeasurements& z,
                                                 const ReconstructionOptions& options);

}  // namespace alexcore
