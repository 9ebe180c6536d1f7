#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "alexcore/estimation/filter_error.hpp"

namespace alexcore {

namespace {
struct FilterErrorData {
  StateSpaceRecord record;
  MatrixX Y_measured;
  VectorX p, x0;
  std::vector<int> free_parameters, noisy_states;
  VectorX R;  // diagonal measurement-noise variances
  bool estimate_R = true;
  IntegrationOptions integration;
  int n_valid = 0;             // valid (sample, channel) entries = whitened innovation rows
  std::vector<int> logdet_row; // per sample: row of its ln det S penalty, -1 if no valid channel
  int n_rows = 0;
};

// What one pass of the filter leaves besides the residual vector.
struct FilterPass {
  MatrixX innovations, predicted;  // N x ny (innovations NaN where missing)
  VectorX R_sum, R_count;          // a-posteriori R estimate: sum of eps^2 + (C P C^T)_jj
};

class FilterErrorLikelihood final : public LikelihoodModel {
 public:
  FilterErrorLikelihood(std::shared_ptr<StateSpaceSystem> system, std::shared_ptr<FilterErrorData> data)
      : sys_(std::move(system)), d_(std::move(data)) {}

  int n_parameters() const override {
    return static_cast<int>(d_->free_parameters.size() + d_->noisy_states.size());
  }
  int n_residuals() const override { return d_->n_rows; }
  int n_information_residuals() const override { return d_->n_valid; }

  bool residuals(const VectorX& theta, VectorX& r) override { return run(theta, &r, nullptr); }

  std::unique_ptr<ResidualModel> clone() const override {
    std::unique_ptr<StateSpaceSystem> s = sys_->clone();
    if (!s) return nullptr;
    return std::make_unique<FilterErrorLikelihood>(std::shared_ptr<StateSpaceSystem>(std::move(s)), d_);
  }

  void update_noise(const VectorX& theta) override {
    if (!d_->estimate_R) return;
    FilterPass pass;
    if (!run(theta, nullptr, &pass)) throw SimulationError("the filter diverges at the current estimate");
    for (int j = 0; j < d_->R.size(); ++j)
      if (pass.R_count[j] > 0) d_->R[j] = std::max(pass.R_sum[j] / pass.R_count[j], 1e-14);
  }

  double cost_offset() const override {
    double c = 0.0;
    for (int j = 0; j < d_->Y_measured.cols(); ++j)
      for (int k = 0; k < d_->Y_measured.rows(); ++k)
        if (std::isfinite(d_->Y_measured(k, j))) c += 0.5 * std::log(d_->R[j]);
    return c;
  }

  // The extended Kalman filter over the record. Residual layout: whitened
  // innovations L^-1 nu_k (S_k = L L^T) for every sample, then one
  // sqrt(ln det S_k - ln det R) per sample, so that 1/2 |r|^2 + offset is the
  // negative log-likelihood.
  bool run(const VectorX& theta, VectorX* r, FilterPass* pass) {
    const FilterErrorData& d = *d_;
    const int N = static_cast<int>(d.record.t.size()), nx = sys_->n_states(), ny = sys_->n_outputs();
    const int np = static_cast<int>(d.free_parameters.size());
    VectorX p = d.p, q = VectorX::Zero(nx);
    for (int i = 0; i < np; ++i) p[d.free_parameters[i]] = theta[i];
    for (size_t i = 0; i < d.noisy_states.size(); ++i) q[d.noisy_states[i]] = theta[np + i] * theta[np + i];
    if (r) r->setZero(d.n_rows);
    if (pass) {
      pass->innovations = MatrixX::Constant(N, ny, std::numeric_limits<double>::quiet_NaN());
      pass->predicted.resize(N, ny);
      pass->R_sum = VectorX::Zero(ny);
      pass->R_count = VectorX::Zero(ny);
    }
    VectorX x = d.x0, xi, y, yi;
    MatrixX P = MatrixX::Zero(nx, nx), Phi(nx, nx), C(ny, nx);
    int row = 0;
    try {
      for (int k = 0; k < N; ++k) {
        if (k > 0) {
          // Prediction: state by the integrator, covariance by its numerical linearisation.
          const double dt = d.record.t[k] - d.record.t[k - 1];
          const VectorX u0 = d.record.U.row(k - 1).transpose(), u1 = d.record.U.row(k).transpose();
          VectorX xp = x;
          propagate_state(*sys_, d.record.t[k - 1], dt, u0, u1, p, d.integration, xp);
          for (int i = 0; i < nx; ++i) {
            const double h = 1e-7 * (1.0 + std::abs(x[i]));
            xi = x;
            xi[i] += h;
            propagate_state(*sys_, d.record.t[k - 1], dt, u0, u1, p, d.integration, xi);
            Phi.col(i) = (xi - xp) / h;
          }
          x = xp;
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
        for (int a = 0; a < m; ++a) {
          Cv.row(a) = C.row(valid[a]);
          nu[a] = d.Y_measured(k, valid[a]) - y[valid[a]];
          Rv[a] = d.R[valid[a]];
        }
        MatrixX S = Cv * P * Cv.transpose();
        S.diagonal() += Rv;
        Eigen::LLT<MatrixX> llt(S);
        if (llt.info() != Eigen::Success || !nu.allFinite()) return false;
        const MatrixX K = llt.solve(Cv * P).transpose();  // P C^T S^-1 (P, S symmetric)
        const VectorX Sinv_nu = llt.solve(nu);
        x += K * nu;
        const MatrixX IKC = MatrixX::Identity(nx, nx) - K * Cv;
        P = IKC * P * IKC.transpose() + K * Rv.asDiagonal() * K.transpose();
        if (r) {
          r->segment(row, m) = llt.matrixL().solve(nu);
          double logdet = 0.0;
          for (int a = 0; a < m; ++a) logdet += 2.0 * std::log(llt.matrixL()(a, a)) - std::log(Rv[a]);
          (*r)[d.logdet_row[k]] = std::sqrt(std::max(logdet, 0.0));
        }
        row += m;
        if (pass) {
          // A-posteriori residual eps = (I - C K) nu = R S^-1 nu and C P+ C^T: their sum estimates R.
          const MatrixX CPC = Cv * P * Cv.transpose();
          for (int a = 0; a < m; ++a) {
            const double eps = Rv[a] * Sinv_nu[a];
            pass->innovations(k, valid[a]) = nu[a];
            pass->R_sum[valid[a]] += eps * eps + CPC(a, a);
            pass->R_count[valid[a]] += 1;
          }
        }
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
  VectorX p0 = p;
  MatrixX Ysim, X;
  simulate_state_space(*system, record, p0, x0, options.integration, Ysim, &X);
  if (options.R.size()) {
    if (options.R.size() != ny || !(options.R.array() > 0.0).all())
      throw ModelError("R must hold one positive variance per output channel");
    d->R = options.R;
  } else {
    if (!options.estimate_R) throw ModelError("a fixed R (estimate_R = false) must be given");
    d->R.resize(ny);
    for (int j = 0; j < ny; ++j) {
      double s = 0.0;
      int n = 0;
      for (int k = 0; k < N; ++k)
        if (std::isfinite(Y_measured(k, j))) s += std::pow(Y_measured(k, j) - Ysim(k, j), 2), ++n;
      d->R[j] = std::max(s / n, 1e-14);
    }
  }
  VectorX theta0(np + nq);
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
  FilterErrorOptions opt = options;
  if (opt.lower.size() == 0) opt.lower = VectorX::Constant(np + nq, -INFINITY);
  if (opt.upper.size() == 0) opt.upper = VectorX::Constant(np + nq, INFINITY);
  if (opt.lower.size() == np + nq)
    for (int i = 0; i < nq; ++i) opt.lower[np + i] = std::max(opt.lower[np + i], 0.0);

  FilterErrorLikelihood model(system, d);
  EstimationResult result = estimate_by_relaxation(model, theta0, opt, progress);
  FilterPass pass;
  model.run(result.theta, nullptr, &pass);
  result.R = d->R.asDiagonal();
  result.process_noise = VectorX::Zero(nx);
  for (int i = 0; i < nq; ++i) result.process_noise[d->noisy_states[i]] = result.theta[np + i];
  result.residuals = pass.innovations;
  result.Y_model = pass.predicted;
  for (int j = 0; j < ny; ++j)
    result.channels.push_back(channel_statistics(result.residuals.col(j), Y_measured.col(j), pass.predicted.col(j),
                                                 options.max_lag));
  return result;
}

}  // namespace alexcore
