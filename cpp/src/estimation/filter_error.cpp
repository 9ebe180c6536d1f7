#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "alexcore/estimation/filter_error.hpp"
#include "alexcore/interrupt.hpp"

namespace alexcore {

namespace {
struct FilterErrorData {
  StateSpaceRecord record;
  MatrixX Y_measured;
  VectorX p, x0;
  std::vector<int> free_parameters, noisy_states;
  VectorX R;                   // fixed measurement-noise variances (estimate_R = false)
  bool estimate_R = true;      // then theta ends with ln R_jj, one per output channel
  VectorX log_R_min;           // lower bounds of ln R_jj: keep ln det S_k - sum ln R_min >= 0
  IntegrationOptions integration;
  int n_valid = 0;             // valid (sample, channel) entries = whitened innovation rows
  std::vector<int> logdet_row; // per sample: row of its ln det S penalty, -1 if no valid channel
  int n_rows = 0;
};

// What one pass of the filter leaves besides the residual vector.
struct FilterPass {
  MatrixX innovations, predicted;  // N x ny (innovations NaN where missing)
};

class FilterErrorLikelihood final : public LikelihoodModel {
 public:
  FilterErrorLikelihood(std::shared_ptr<StateSpaceSystem> system, std::shared_ptr<FilterErrorData> data)
      : sys_(std::move(system)), d_(std::move(data)) {}

  int n_information_parameters() const override {
    return static_cast<int>(d_->free_parameters.size() + d_->noisy_states.size());
  }
  int n_parameters() const override {
    return n_information_parameters() + (d_->estimate_R ? static_cast<int>(d_->Y_measured.cols()) : 0);
  }
  int n_residuals() const override { return d_->n_rows; }
  int n_information_residuals() const override { return d_->n_valid; }

  bool residuals(const VectorX& theta, VectorX& r) override { return run(theta, &r, nullptr); }

  std::unique_ptr<ResidualModel> clone() const override {
    std::unique_ptr<StateSpaceSystem> s = sys_->clone();
    if (!s) return nullptr;
    return std::make_unique<FilterErrorLikelihood>(std::shared_ptr<StateSpaceSystem>(std::move(s)), d_);
  }

  // R is part of theta (Gauss-Newton on all noise parameters at once): nothing to relax.
  bool update_noise(const VectorX&) override { return false; }

  double cost_offset() const override {
    double c = 0.0;
    for (int j = 0; j < d_->Y_measured.cols(); ++j)
      for (int k = 0; k < d_->Y_measured.rows(); ++k)
        if (std::isfinite(d_->Y_measured(k, j))) c += 0.5 * d_->log_R_min[j];
    return c;
  }

  VectorX noise_variances(const VectorX& theta) const {
    return d_->estimate_R ? VectorX(theta.tail(d_->Y_measured.cols()).array().exp()) : d_->R;
  }

  // The extended Kalman filter over the record. Residual layout: whitened
  // innovations L^-1 nu_k (S_k = L L^T) for every sample, then one
  // sqrt(ln det S_k - sum ln R_min) per sample, so that 1/2 |r|^2 + offset is
  // the negative log-likelihood.
  bool run(const VectorX& theta, VectorX* r, FilterPass* pass) {
    const FilterErrorData& d = *d_;
    const int N = static_cast<int>(d.record.t.size()), nx = sys_->n_states(), ny = sys_->n_outputs();
    const int np = static_cast<int>(d.free_parameters.size());
    VectorX p = d.p, q = VectorX::Zero(nx);
    for (int i = 0; i < np; ++i) p[d.free_parameters[i]] = theta[i];
    for (size_t i = 0; i < d.noisy_states.size(); ++i) q[d.noisy_states[i]] = theta[np + i] * theta[np + i];
    const VectorX R = noise_variances(theta);
    if (r) r->setZero(d.n_rows);
    if (pass) {
      pass->innovations = MatrixX::Constant(N, ny, std::numeric_limits<double>::quiet_NaN());
      pass->predicted.resize(N, ny);
    }
    VectorX x = d.x0, xi, y, yi, xdot, xdoti;
    MatrixX P = MatrixX::Zero(nx, nx), A(nx, nx), C(ny, nx);
    const MatrixX I = MatrixX::Identity(nx, nx);
    int row = 0;
    try {
      for (int k = 0; k < N; ++k) {
        check_interrupt();
        if (k > 0) {
          // Prediction: the state by the integrator; its transition matrix is what RK4
          // gives for the system linearised about the estimate (4th-order Taylor series).
          const double t0 = d.record.t[k - 1], dt = d.record.t[k] - t0;
          const VectorX u0 = d.record.U.row(k - 1).transpose(), u1 = d.record.U.row(k).transpose();
          sys_->derivatives(t0, x, u0, p, xdot);
          for (int i = 0; i < nx; ++i) {
            const double h = 1e-7 * (1.0 + std::abs(x[i]));
            xi = x;
            xi[i] += h;
            sys_->derivatives(t0, xi, u0, p, xdoti);
            A.col(i) = (xdoti - xdot) / h;
          }
          const MatrixX Adt = A * dt;
          const MatrixX Phi = I + Adt * (I + Adt / 2.0 * (I + Adt / 3.0 * (I + Adt / 4.0)));
          propagate_state(*sys_, t0, dt, u0, u1, p, d.integration, x);
          // Process noise over the interval by the trapezoidal rule.
          const MatrixX PhiQ = Phi * q.asDiagonal();
          P = Phi * P * Phi.transpose() + 0.5 * dt * (PhiQ * Phi.transpose() + MatrixX(q.asDiagonal()));
          if (!x.allFinite() || !P.allFinite() || x.lpNorm<Eigen::Infinity>() > d.integration.divergence_limit)
            return false;
        }
        const VectorX u = d.record.U.row(k).transpose();
        sys_->outputs(d.record.t[k], x, u, p, y);
        if (y.size() != ny) throw ModelError("h returned " + std::to_string(y.size()) + " outputs, expected " + std::to_string(ny));
        for (int i = 0; i < nx; ++i) {
          const double h = 1e-7 * (1.0 + std::abs(x[i]));
          xi = x;
          xi[i] += h;
          sys_->outputs(d.record.t[k], xi, u, p, yi);
          C.col(i) = (yi - y) / h;
        }
        if (pass) pass->predicted.row(k) = y.transpose();
        std::vector<int> valid;
        for (int j = 0; j < ny; ++j)
          if (std::isfinite(d.Y_measured(k, j))) valid.push_back(j);
        const int m = static_cast<int>(valid.size());
        if (m == 0) continue;
        MatrixX Cv(m, nx);
        VectorX nu(m), Rv(m);
        double log_R_min = 0.0;
        for (int a = 0; a < m; ++a) {
          Cv.row(a) = C.row(valid[a]);
          nu[a] = d.Y_measured(k, valid[a]) - y[valid[a]];
          Rv[a] = R[valid[a]];
          log_R_min += d.log_R_min[valid[a]];
        }
        MatrixX S = Cv * P * Cv.transpose();
        S.diagonal() += Rv;
        Eigen::LLT<MatrixX> llt(S);
        if (llt.info() != Eigen::Success || !nu.allFinite()) return false;
        const MatrixX K = llt.solve(Cv * P).transpose();  // P C^T S^-1 (P, S symmetric)
        x += K * nu;
        const MatrixX IKC = I - K * Cv;
        P = IKC * P * IKC.transpose() + K * Rv.asDiagonal() * K.transpose();  // Joseph form
        if (r) {
          r->segment(row, m) = llt.matrixL().solve(nu);
          double logdet = 0.0;
          for (int a = 0; a < m; ++a) logdet += 2.0 * std::log(llt.matrixL()(a, a));
          (*r)[d.logdet_row[k]] = std::sqrt(std::max(logdet - log_R_min, 0.0));
        }
        row += m;
        if (pass)
          for (int a = 0; a < m; ++a) pass->innovations(k, valid[a]) = nu[a];
      }
    } catch (const SimulationError&) {
      return false;
    }
    return !r || r->allFinite();
  }

 private:
  std::shared_ptr<StateSpaceSystem> sys_;
  std::shared_ptr<FilterErrorData> d_;
};
}  // namespace

EstimationResult estimate_filter_error(std::shared_ptr<StateSpaceSystem> system, const StateSpaceRecord& record,
                                       const MatrixX& Y_measured, const VectorX& p, const VectorX& x0,
                                       const std::vector<int>& free_parameters, const FilterErrorOptions& options,
                                       const ProgressCallback& progress) {
  if (!system) throw ModelError("estimate_filter_error without a system");
  check_record(*system, record);
  const int N = static_cast<int>(record.t.size()), nx = system->n_states(), ny = system->n_outputs();
  if (Y_measured.rows() != N || Y_measured.cols() != ny)
    throw ModelError("measurements must be " + std::to_string(N) + " samples x " + std::to_string(ny) + " outputs");
  auto d = std::make_shared<FilterErrorData>();
  d->record = record;
  d->Y_measured = Y_measured;
  d->p = p;
  d->x0 = x0;
  d->free_parameters = free_parameters;
  d->integration = options.integration;
  d->estimate_R = options.estimate_R;
  for (int i : free_parameters)
    if (i < 0 || i >= p.size()) throw ModelError("free parameter index out of range");
  if (options.process_noise_states.empty())
    for (int i = 0; i < nx; ++i) d->noisy_states.push_back(i);
  else
    d->noisy_states = options.process_noise_states;
  for (int i : d->noisy_states)
    if (i < 0 || i >= nx) throw ModelError("process-noise state index out of range");
  const int np = static_cast<int>(free_parameters.size()), nq = static_cast<int>(d->noisy_states.size());

  for (int j = 0; j < ny; ++j) {
    int n = 0;
    for (int k = 0; k < N; ++k) n += std::isfinite(Y_measured(k, j));
    if (n == 0)
      throw ModelError((static_cast<int>(options.output_names.size()) > j ? "output channel '" + options.output_names[j] + "'"
                                                                           : "output channel " + std::to_string(j)) +
                       " has no valid (non-NaN) samples");
  }
  d->logdet_row.assign(N, -1);
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < ny; ++j) d->n_valid += std::isfinite(Y_measured(k, j));
  d->n_rows = d->n_valid;
  for (int k = 0; k < N; ++k) {
    bool any = false;
    for (int j = 0; j < ny; ++j) any = any || std::isfinite(Y_measured(k, j));
    if (any) d->logdet_row[k] = d->n_rows++;
  }

  // Start values: R and F from an output-error simulation at the start values.
  MatrixX Ysim, X;
  simulate_state_space(*system, record, p, x0, options.integration, Ysim, &X);
  VectorX R0(ny);
  if (options.R.size()) {
    if (options.R.size() != ny || !(options.R.array() > 0.0).all())
      throw ModelError("R must hold one positive variance per output channel");
    R0 = options.R;
  } else {
    if (!options.estimate_R) throw ModelError("a fixed R (estimate_R = false) must be given");
    for (int j = 0; j < ny; ++j) {
      double s = 0.0, sy = 0.0;
      int n = 0;
      for (int k = 0; k < N; ++k)
        if (std::isfinite(Y_measured(k, j))) s += std::pow(Y_measured(k, j) - Ysim(k, j), 2), sy += std::pow(Y_measured(k, j), 2), ++n;
      R0[j] = std::max(s / n, 1e-12 * std::max(sy / n, 1e-300));
    }
  }
  d->R = R0;
  // ln R may go 8 decades below its start (the output-error residuals overstate it).
  d->log_R_min = (R0.array().log() - 8.0 * std::log(10.0)).matrix();
  const int nr = options.estimate_R ? ny : 0;
  VectorX theta0(np + nq + nr);
  for (int i = 0; i < np; ++i) theta0[i] = p[free_parameters[i]];
  const double dt_mean = (record.t[N - 1] - record.t[0]) / (N - 1);
  for (int i = 0; i < nq; ++i) {
    if (options.process_noise.size()) {
      if (options.process_noise.size() != nq) throw ModelError("process_noise needs one start value per noisy state");
      theta0[np + i] = options.process_noise[i];
    } else {
      // A tenth of the simulated state's rate of change, as a white-noise intensity.
      const VectorX dx = X.col(d->noisy_states[i]).tail(N - 1) - X.col(d->noisy_states[i]).head(N - 1);
      const double sd = std::sqrt((dx.array() - dx.mean()).square().mean());
      theta0[np + i] = std::max(0.1 * sd / std::sqrt(dt_mean), 1e-6);
    }
  }
  if (nr) theta0.tail(nr) = R0.array().log().matrix();
  FilterErrorOptions opt = options;
  const int nt = np + nq + nr;
  auto extend = [&](VectorX v, double fill) {
    if (v.size() == 0) v = VectorX::Constant(np + nq, fill);
    if (v.size() != np + nq) throw ModelError("bounds must have one entry per estimated parameter and process-noise std");
    VectorX e(nt);
    e << v, VectorX::Constant(nr, fill);
    return e;
  };
  opt.lower = extend(options.lower, -INFINITY);
  opt.upper = extend(options.upper, INFINITY);
  for (int i = 0; i < nq; ++i) opt.lower[np + i] = std::max(opt.lower[np + i], 0.0);
  for (int j = 0; j < nr; ++j) {
    opt.lower[np + nq + j] = d->log_R_min[j];
    opt.upper[np + nq + j] = theta0[np + nq + j] + 2.0 * std::log(10.0);
  }
  if (!opt.parameter_names.empty())
    for (int j = 0; j < nr; ++j)
      opt.parameter_names.push_back("ln R." + (static_cast<int>(options.output_names.size()) > j ? options.output_names[j] : std::to_string(j)));

  FilterErrorLikelihood model(system, d);
  EstimationResult result = estimate_by_relaxation(model, theta0, opt, progress);
  FilterPass pass;
  model.run(result.theta, nullptr, &pass);
  result.R = model.noise_variances(result.theta).asDiagonal();
  result.process_noise = VectorX::Zero(nx);
  for (int i = 0; i < nq; ++i) result.process_noise[d->noisy_states[i]] = result.theta[np + i];
  // Report theta = [p(free), F]; R is in result.R.
  result.theta = result.theta.head(np + nq).eval();
  result.theta0 = result.theta0.head(np + nq).eval();
  for (IterationInfo& h : result.history) h.theta = h.theta.head(np + nq).eval();
  result.residuals = pass.innovations;
  result.Y_model = pass.predicted;
  for (int j = 0; j < ny; ++j)
    result.channels.push_back(channel_statistics(result.residuals.col(j), Y_measured.col(j), pass.predicted.col(j),
                                                 options.max_lag));
  return result;
}

EstimationResult estimate_filter_error(StateSpaceSystem& system, const StateSpaceRecord& record,
                                       const MatrixX& Y_measured, const VectorX& p, const VectorX& x0,
                                       const std::vector<int>& free_parameters, const FilterErrorOptions& options,
                                       const ProgressCallback& progress) {
  // Not owned: clones made for parallel differences are owned by the estimator.
  std::shared_ptr<StateSpaceSystem> borrowed(&system, [](StateSpaceSystem*) {});
  return estimate_filter_error(borrowed, record, Y_measured, p, x0, free_parameters, options, progress);
}

}  // namespace alexcore
