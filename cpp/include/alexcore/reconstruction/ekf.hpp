// Error-state extended Kalman filter for flight-path reconstruction: strapdown
// prediction driven by the IMU, updates from GPS position and velocity, AHRS
// attitude, and the parafoil's flight assumption (horizontal air-relative
// velocity = airspeed along heading + offset; ground velocity = air + wind).
#pragma once

#include <vector>

#include "alexcore/reconstruction/navigation_state.hpp"

namespace alexcore {

// The error-state transition over one step is identity but for its first
// kNavigationRows rows (position, velocity, attitude errors); F holds those rows.
constexpr int kNavigationRows = 9;
// F * M for an n x n matrix M.
MatrixX apply_transition(const MatrixX& F, const MatrixX& M);

// What the smoother needs from the forward pass, one entry per sample:
// predicted[k] and filtered[k] are the estimates at sample k before and after
// its measurements; transition[k] maps the error at k-1 to k (identity at k=0).
struct FilterPass {
  StateLayout layout;
  std::vector<NavigationState> predicted, filtered;
  std::vector<MatrixX> predicted_cov, filtered_cov;
  std::vector<MatrixX> transition;  // kNavigationRows x n each
  MatrixX innovation;      // N x kInnovationChannels, NaN where nothing was measured
  MatrixX innovation_std;  // predicted 1-sigma of each innovation
  Eigen::MatrixXi rejected;  // 1 where the innovation failed the gate and was not used
  explicit FilterPass(const StateLayout& l) : layout(l) {}
};

// Throws ModelError for inconsistent inputs (sizes, dt, no usable first sample).
FilterPass run_ekf(const FlightMeasurements& z, const ReconstructionOptions& options);

}  // namespace alexcore
