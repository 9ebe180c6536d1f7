// One flight record as the filter-error estimator sees it (docs/estimation.md,
// "Turbulent records"): an extended Kalman filter whose prediction is the DAE
// itself, integrated from each sample to the next from the corrected state,
// and whose gains come from the flight linearised piecewise along its path
// with Dryden gusts on the gust inputs (GustFilterModel, built in Python by
// python/alexcore/diagnosis/turbulence.py at fixed gust intensities).
//
// Its outputs are the whitened innovations S_k^-1/2 nu_k, negated: output error
// on them against zero measurements (NaN where the record has none) is the
// filter-error likelihood at fixed gains, so the output-error estimator (its
// Levenberg-Marquardt, parallel differences over clones, Cramer-Rao bounds)
// serves the filter-error fit unchanged.
#pragma once

#include <memory>
#include <vector>

#include "alexcore/estimation/linear_filter.hpp"
#include "alexcore/flight_output_simulator.hpp"

namespace alexcore {

struct GustFilterModel {
  // The linear model over one sample, piecewise along the flight (PiecewiseLinearModel):
  // x_{k+1} = Phi_j x_k + w (cov Q_j), e_k = C_j x_k + v (diag R); x = [airframe states;
  // shaping-filter states], x_0 ~ N(0, P0). The airframe states are the reduced-coordinate
  // deviation [dy; dy'] = basis x_air in segment j's coordinates N[j] (nv x nd):
  // q (+) N dy, v + N dy'.
  PiecewiseLinearModel linear;
  std::vector<MatrixX> N;
  MatrixX P0;
  VectorX R;
  MatrixX basis;  // 2 nd x n_airframe
  MatrixX H;      // 3 x n_gust: gust_u, gust_v, gust_w (heading axes) from the shaping-filter states
  std::vector<int> gust_inputs;  // the input-table columns of gust_u, gust_v, gust_w
  // Channel positions of vn and ve (-1: not fitted): the model's are in heading axes, so their
  // innovations are turned by the measured heading psi (one per sample) before the update.
  int vn = -1, ve = -1;
  VectorX psi;
};

class FlightFilterSimulator : public OutputSimulator {
 public:
  // measured: the record's channels (n_samples x n_outputs, NaN = missing), as setup.channels.
  FlightFilterSimulator(FlightRecordSetup setup, GustFilterModel model, MatrixX measured);
  int n_parameters() const override { return record_.n_parameters(); }
  int n_samples() const override { return record_.n_samples(); }
  int n_outputs() const override { return record_.n_outputs(); }
  void simulate(const VectorX& theta, MatrixX& Y) override;
  std::unique_ptr<OutputSimulator> clone() const override;

  struct Pass {
    MatrixX predicted;    // y_k|k-1 (n_samples x n_outputs), vn/ve in north/east axes
    MatrixX innovations;  // measured - predicted, NaN where missing
    MatrixX whitened;     // S_k^-1/2 nu_k, NaN where missing
    double neg_log_likelihood = 0.0;  // 1/2 sum (nu^T S^-1 nu + ln det S), without the 2 pi term
    long steps = 0;                   // IDAS steps over all samples
  };
  Pass run(const VectorX& theta) const;

 private:
  struct Gains {  // per sample: its segment, the valid channels, K (n x |valid|), S^-1/2 (|valid| square)
    std::vector<int> segment;
    std::vector<std::vector<Eigen::Index>> valid;
    std::vector<MatrixX> K, W;
    double half_log_det = 0.0;  // 1/2 sum ln det S_k
  };
  FlightOutputSimulator record_;
  GustFilterModel m_;
  MatrixX measured_;
  std::shared_ptr<const Gains> gains_;
};

}  // namespace alexcore
