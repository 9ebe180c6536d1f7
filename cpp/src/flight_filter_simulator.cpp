#include "alexcore/flight_filter_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Eigenvalues>

#include "alexcore/algorithms.hpp"
#include "alexcore/estimation/linear_filter.hpp"
#include "alexcore/interrupt.hpp"

namespace alexcore {

namespace {

// The rows lo..hi of a table (hi inclusive).
InputTable rows(const InputTable& in, Eigen::Index lo, Eigen::Index hi) {
  InputTable out;
  out.names = in.names;
  out.t = in.t.segment(lo, hi - lo + 1);
  out.u = in.u.middleRows(lo, hi - lo + 1);
  return out;
}

}  // namespace

FlightFilterSimulator::FlightFilterSimulator(FlightRecordSetup setup, GustFilterModel model, MatrixX measured)
    : record_(std::move(setup)), m_(std::move(model)), measured_(std::move(measured)) {
  const FlightRecordSetup& s = record_.setup();
  const Eigen::Index ny = n_outputs(), N = n_samples();
  auto fail = [](const std::string& what) { throw ModelError("filter-error simulator: " + what); };
  m_.linear.check("filter-error simulator", N);
  if (m_.N.size() != m_.linear.starts.size()) fail("the model needs one N per segment");
  const Eigen::Index n = m_.linear.Phi[0].rows(), ng = m_.H.cols(), nd = m_.N[0].cols();
  if (measured_.rows() != N || measured_.cols() != ny)
    fail("the measurements must be " + std::to_string(N) + " x " + std::to_string(ny) + " (samples x channels)");
  if (m_.linear.C[0].rows() != ny) fail("C must have one row per channel (" + std::to_string(ny) + ")");
  for (const MatrixX& Nj : m_.N)
    if (Nj.rows() != s.system->model.nv || Nj.cols() != nd) fail("every N must be nv x nd");
  if (m_.H.rows() != 3 || ng > n || m_.gust_inputs.size() != 3) fail("H must be 3 x (shaping-filter states), with three gust inputs");
  for (int c : m_.gust_inputs)
    if (c < 0 || c >= static_cast<int>(s.inputs.names.size())) fail("a gust input column is out of range");
  if (m_.basis.rows() != 2 * nd || m_.basis.cols() != n - ng) fail("basis must be 2 nd x (airframe states)");
  if (s.inputs.t.size() <= N || !(s.inputs.t.head(N) - s.t_out).isZero(0.0))
    fail("the input table must be sampled at the record's times, and held beyond its end");
  if ((m_.vn >= 0) != (m_.ve >= 0) || m_.vn >= ny || m_.ve >= ny) fail("vn and ve come together");
  if (m_.vn >= 0) {
    if (m_.psi.size() != N || !m_.psi.allFinite()) fail("the measured heading must be finite at every sample");
    for (Eigen::Index k = 0; k < N; ++k)
      if (std::isfinite(measured_(k, m_.vn)) != std::isfinite(measured_(k, m_.ve)))
        fail("vn and ve must be missing together (sample " + std::to_string(k) + ")");
  }

  // The gains along the record's segments and pattern of valid channels, once: they do not depend on theta.
  auto g = std::make_shared<Gains>();
  CovarianceRecursion cov(m_.linear, m_.R, m_.P0, N);
  g->segment.resize(N);
  g->valid.resize(N);
  g->K.resize(N);
  g->W.resize(N);
  for (Eigen::Index k = 0; k < N; ++k) {
    if (k > 0) cov.predict();
    g->segment[k] = cov.segment();
    for (Eigen::Index j = 0; j < ny; ++j)
      if (std::isfinite(measured_(k, j))) g->valid[k].push_back(j);
    cov.update(g->valid[k]);
    if (g->valid[k].empty()) continue;
    g->K[k] = cov.gain();
    g->W[k] = Eigen::SelfAdjointEigenSolver<MatrixX>(cov.innovation_covariance()).operatorInverseSqrt();
    g->half_log_det += cov.factor().matrixLLT().diagonal().array().log().sum();
  }
  gains_ = std::move(g);
}

FlightFilterSimulator::Pass FlightFilterSimulator::run(const VectorX& theta) const {
  if (theta.size() != n_parameters()) throw ModelError("filter-error simulator: theta has the wrong size");
  const FlightRecordSetup& s = record_.setup();
  const System& sys = *s.system;
  const Model& model = sys.model;
  const Gains& g = *gains_;
  const Eigen::Index N = n_samples(), ny = n_outputs(), n = m_.linear.Phi[0].rows(), ng = m_.H.cols(), na = n - ng;
  const Eigen::Index nd = m_.N[0].cols();
  const VectorX p = record_.system_parameters(theta);
  const SensorConfig cfg = record_.sensor_config(theta);
  const double delay = sys.actuator ? sys.actuator->delay(p) : 0.0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Every sample restarts IDAS at order 1: from IDAS' own first step (~1e-5 s here) it takes twice
  // the steps of a first step of a quarter sample (docs/estimation.md, "Turbulent records").
  SimulationOptions options = s.options;
  if (options.initial_step == 0.0 && N > 1) options.initial_step = 0.25 * (s.t_out[1] - s.t_out[0]);

  Pass pass;
  pass.predicted.setConstant(N, ny, nan);
  pass.innovations.setConstant(N, ny, nan);
  pass.whitened.setConstant(N, ny, nan);
  State x = record_.initial_state(p);
  VectorX vdot = consistent_state(sys, p, s.inputs, s.t_out[0], x.q, x.v, x.z).vdot;
  VectorX gust = VectorX::Zero(ng), y_all(kSensorChannels), t2(2);
  Data data(model);
  for (Eigen::Index k = 0; k < N; ++k) {
    check_interrupt();
    if (k > 0) {
      // The DAE from the corrected state over one sample, the gusts the filter's, linear in between
      // and held after; the table reaches back over the actuator's dead time.
      Eigen::Index lo = k - 1;
      while (lo > 0 && s.t_out[lo] > s.t_out[k - 1] - delay) --lo;
      InputTable in = rows(s.inputs, lo, k + 1);
      const VectorX u0 = m_.H * gust;
      gust = m_.linear.Phi[g.segment[k - 1]].bottomRightCorner(ng, ng) * gust;
      const VectorX u1 = m_.H * gust;
      for (int c = 0; c < 3; ++c) {
        in.u.col(m_.gust_inputs[c]).setConstant(u0[c]);
        in.u.col(m_.gust_inputs[c]).tail(2).setConstant(u1[c]);
      }
      t2 << s.t_out[k - 1], s.t_out[k];
      Trajectory tr;
      try {
        tr = alexcore::simulate(sys, p, in, x, t2, options);
      } catch (const ModelError& e) {  // a corrected state off the constraints: this theta's filter diverged
        throw SimulationError("filter-error simulator: the state corrected at t = " + std::to_string(s.t_out[k - 1]) +
                              " s (sample " + std::to_string(k - 1) + ") cannot be flown on: " + e.what());
      }
      x = State{tr.q.row(1).transpose(), tr.v.row(1).transpose(), tr.z.row(1).transpose()};
      vdot = tr.vdot.row(1).transpose();
      pass.steps += tr.stats.steps;
    }
    measure(model, data, cfg, x.q, x.v, vdot, y_all);
    const std::vector<Eigen::Index>& valid = g.valid[k];
    VectorX nu(valid.size());
    for (Eigen::Index j = 0; j < ny; ++j) pass.predicted(k, j) = y_all[s.channels[j]];
    for (size_t a = 0; a < valid.size(); ++a) {
      const Eigen::Index j = valid[a];
      if (!std::isfinite(pass.predicted(k, j)))
        throw SimulationError("filter-error simulator: the model's " + sensor_channel_names()[s.channels[j]] +
                              " is not defined at t = " + std::to_string(s.t_out[k]) + " s (sample " +
                              std::to_string(k) + "), where the record has it");
      double d = measured_(k, j) - pass.predicted(k, j);
      if (is_wrapped_angle(s.channels[j])) d = std::remainder(d, 2.0 * M_PI);
      pass.innovations(k, j) = nu[a] = d;
    }
    if (valid.empty()) continue;
    if (m_.vn >= 0 && std::isfinite(measured_(k, m_.vn))) {  // north/east -> heading axes
      const auto a = std::find(valid.begin(), valid.end(), m_.vn) - valid.begin();
      const auto b = std::find(valid.begin(), valid.end(), m_.ve) - valid.begin();
      const double c = std::cos(m_.psi[k]), sn = std::sin(m_.psi[k]), e_n = nu[a], e_e = nu[b];
      nu[a] = c * e_n + sn * e_e;
      nu[b] = -sn * e_n + c * e_e;
    }
    const VectorX w = g.W[k] * nu;
    for (size_t a = 0; a < valid.size(); ++a) pass.whitened(k, valid[a]) = w[a];
    pass.neg_log_likelihood += 0.5 * w.squaredNorm();

    const VectorX delta = g.K[k] * nu;
    const VectorX dy = m_.basis * delta.head(na);
    const MatrixX& Nk = m_.N[g.segment[k]];
    x.q = integrate(model, x.q, Nk * dy.head(nd));
    x.v += Nk * dy.tail(nd);
    gust += delta.tail(ng);
  }
  pass.neg_log_likelihood += g.half_log_det;
  return pass;
}

void FlightFilterSimulator::simulate(const VectorX& theta, MatrixX& Y) { Y = -run(theta).whitened; }

std::unique_ptr<OutputSimulator> FlightFilterSimulator::clone() const {
  return std::unique_ptr<OutputSimulator>(new FlightFilterSimulator(*this));
}

}  // namespace alexcore
