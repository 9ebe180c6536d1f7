// Rauch-Tung-Striebel smoother over a FilterPass, on the state manifold.
#pragma once

#include "alexcore/reconstruction/ekf.hpp"

namespace alexcore {

struct SmoothedTrajectory {
  std::vector<NavigationState> state;
  std::vector<MatrixX> cov;  // error-state covariance at each sample
};

SmoothedTrajectory rts_smooth(const FilterPass& pass);

}  // namespace alexcore
