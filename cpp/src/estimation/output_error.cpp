#include <cmath>
#include <limits>
#include <sstream>

#include "alexcore/estimation/output_error.hpp"

namespace alexcore {

namespace {
std::string channel_name(const EstimatorOptions& o, int j) {
  if (static_cast<int>(o.output_names.size()) > j) return "output channel '" + o.output_names[j] + "'";
  return "output channel " + std::to_string(j);
}

std::string sample_name(const EstimatorOptions& o, int k) {
  std::ostringstream m;
  m << "sample " << k;
  if (o.sample_times.size() > k) m << " (t = " << o.sample_times[k] << " s)";
  return m.str();
}

// The data shared by a likelihood model and its clones.
struct OutputErrorData {
  MatrixX Y_measured;
  std::vector<int> row, col;  // the valid (sample, channel) entries: the residual layout
  VectorX weights;            // per channel
  VectorX R;                  // diagonal noise variances
  VectorX n_valid;            // valid samples per used channel
  bool estimate_R = true;
  const EstimatorOptions* options = nullptr;  // for the names in messages
};

class OutputErrorLikelihood final : public LikelihoodModel {
 public:
  OutputErrorLikelihood(OutputSimulator& simulator, std::shared_ptr<OutputErrorData> data)
      : sim_(&simulator), data_(std::move(data)) {}

  int n_parameters() const override { return sim_->n_parameters(); }
  int n_residuals() const override { return static_cast<int>(data_->row.size()); }

  bool residuals(const VectorX& theta, VectorX& r) override {
    if (!simulate(theta)) return false;
    fill(r);
    return r.allFinite();
  }

  bool jacobian(const VectorX& theta, VectorX& r, MatrixX& J) override {
    // The output sensitivities do not depend on R: after a noise update at the
    // same estimate they are re-weighted, not simulated again.
    if (dY_theta_.size() != theta.size() || dY_theta_ != theta) {
      dY_theta_.resize(0);
      if (!sim_->sensitivities(theta, Y_dY_, dY_)) return false;
      if (static_cast<int>(dY_.size()) != n_parameters())
        throw ModelError("sensitivities: expected one matrix per parameter");
      dY_theta_ = theta;
    }
    const std::vector<MatrixX>& dY = dY_;
    Y_ = Y_dY_;
    fill(r);
    J.resize(n_residuals(), n_parameters());
    for (int p = 0; p < n_parameters(); ++p)
      for (int i = 0; i < n_residuals(); ++i) J(i, p) = -weight(data_->col[i]) * dY[p](data_->row[i], data_->col[i]);
    return true;
  }

  std::unique_ptr<ResidualModel> clone() const override {
    std::unique_ptr<OutputSimulator> c = sim_->clone();
    if (!c) return nullptr;
    auto m = std::make_unique<OutputErrorLikelihood>(*c, data_);
    m->owned_ = std::move(c);
    return m;
  }

  bool update_noise(const VectorX& theta) override {
    if (!data_->estimate_R) return false;
    if (!simulate(theta)) throw SimulationError("the simulation diverges at the current estimate");
    data_->R = residual_variances();
    return true;
  }

  double cost_offset() const override {
    double c = 0.0;
    for (int j = 0; j < data_->R.size(); ++j)
      if (data_->n_valid[j] > 0) c += 0.5 * data_->n_valid[j] * std::log(data_->R[j]);
    return c;
  }

  // Mean squared residual per channel (all channels with data, used or not).
  VectorX residual_variances() const {
    const MatrixX& Ym = data_->Y_measured;
    VectorX R(Ym.cols());
    for (int j = 0; j < Ym.cols(); ++j) {
      double s = 0.0, sy = 0.0;
      int n = 0;
      for (int k = 0; k < Ym.rows(); ++k)
        if (std::isfinite(Ym(k, j))) {
          const double e = Ym(k, j) - Y_(k, j);
          s += e * e;
          sy += Ym(k, j) * Ym(k, j);
          ++n;
        }
      // A floor keeps a perfectly fitted channel from getting an infinite weight.
      R[j] = n ? std::max(s / n, 1e-14 * std::max(sy / n, 1e-300)) : std::numeric_limits<double>::quiet_NaN();
      if (n && !std::isfinite(R[j])) overflow(j);
    }
    return R;
  }

  // A mean square residual beyond the doubles (a measurement of 1e300) would make
  // the channel's weight 0 and the cost infinite: name the largest residual.
  [[noreturn]] void overflow(int j) const {
    const MatrixX& Ym = data_->Y_measured;
    int worst = 0;
    double largest = -1.0;
    for (int k = 0; k < Ym.rows(); ++k)
      if (std::isfinite(Ym(k, j)) && !(std::abs(Ym(k, j) - Y_(k, j)) <= largest)) {
        largest = std::abs(Ym(k, j) - Y_(k, j));
        worst = k;
      }
    std::ostringstream m;
    m << channel_name(*data_->options, j) << ": the mean square residual overflows; the largest residual is "
      << largest << " at " << sample_name(*data_->options, worst) << ", measured " << Ym(worst, j) << ", simulated "
      << Y_(worst, j);
    throw ModelError(m.str());
  }

  bool colored_information(const VectorX& r, const MatrixX& J, const std::vector<int>& record_starts,
                           int max_lag, MatrixX& B) const override {
    // Rows are sqrt(w/R) (y_measured - y) and -sqrt(w/R) dy: one more sqrt(w/R) makes the
    // latter the R^-1-weighted sensitivities, its inverse the former the residuals.
    const MatrixX& Ym = data_->Y_measured;
    std::vector<MatrixX> G(Ym.cols(), MatrixX::Zero(Ym.rows(), J.cols()));
    MatrixX E = MatrixX::Constant(Ym.rows(), Ym.cols(), std::numeric_limits<double>::quiet_NaN());
    for (int i = 0; i < n_residuals(); ++i) {
      const int k = data_->row[i], j = data_->col[i];
      G[j].row(k) = weight(j) * J.row(i);
      E(k, j) = r[i] / weight(j);
    }
    B = alexcore::colored_information(G, E, record_starts, max_lag);
    return true;
  }

  const MatrixX& simulated() const { return Y_; }

 private:
  double weight(int j) const { return std::sqrt(data_->weights[j] / data_->R[j]); }

  bool simulate(const VectorX& theta) {
    try {
      sim_->simulate(theta, Y_);
    } catch (const SimulationError&) {
      return false;
    }
    if (Y_.rows() != data_->Y_measured.rows() || Y_.cols() != data_->Y_measured.cols())
      throw ModelError("the simulator returned " + std::to_string(Y_.rows()) + " x " +
                       std::to_string(Y_.cols()) + " outputs, the measurements are " +
                       std::to_string(data_->Y_measured.rows()) + " x " +
                       std::to_string(data_->Y_measured.cols()));
    return true;
  }

  void fill(VectorX& r) const {
    r.resize(n_residuals());
    for (int i = 0; i < n_residuals(); ++i) {
      const int k = data_->row[i], j = data_->col[i];
      r[i] = weight(j) * (data_->Y_measured(k, j) - Y_(k, j));
    }
  }

  OutputSimulator* sim_;
  std::unique_ptr<OutputSimulator> owned_;
  std::shared_ptr<OutputErrorData> data_;
  MatrixX Y_;
  VectorX dY_theta_;  // where dY_ and Y_dY_ (the outputs there) were simulated
  MatrixX Y_dY_;
  std::vector<MatrixX> dY_;
};
}  // namespace

EstimationResult estimate_output_error(OutputSimulator& simulator, const MatrixX& Y_measured,
                                       const VectorX& theta0, const OutputErrorOptions& options,
                                       const ProgressCallback& progress) {
  const int N = simulator.n_samples(), ny = simulator.n_outputs();
  if (Y_measured.rows() != N || Y_measured.cols() != ny)
    throw ModelError("measurements are " + std::to_string(Y_measured.rows()) + " x " +
                     std::to_string(Y_measured.cols()) + ", the simulator gives " + std::to_string(N) +
                     " samples x " + std::to_string(ny) + " outputs");
  auto data = std::make_shared<OutputErrorData>();
  data->Y_measured = Y_measured;
  data->weights = options.weights.size() ? options.weights : VectorX::Ones(ny);
  if (data->weights.size() != ny) throw ModelError("weights must have one entry per output channel");
  data->n_valid = VectorX::Zero(ny);
  for (int j = 0; j < ny; ++j) {
    if (!(data->weights[j] >= 0.0)) throw ModelError("weight of " + channel_name(options, j) + " is negative");
    if (data->weights[j] == 0.0) continue;
    for (int k = 0; k < N; ++k)
      if (std::isfinite(Y_measured(k, j))) data->n_valid[j] += 1;
    if (data->n_valid[j] == 0)
      throw ModelError(channel_name(options, j) + " is used but has no valid (non-NaN) samples");
  }
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < ny; ++j) {
      if (std::isinf(Y_measured(k, j)))  // NaN is a missing sample, an infinity an error
        throw ModelError(channel_name(options, j) + " is infinite at " + sample_name(options, k));
      if (data->weights[j] > 0.0 && std::isfinite(Y_measured(k, j))) {
        data->row.push_back(k);
        data->col.push_back(j);
      }
    }
  data->estimate_R = options.estimate_R;
  data->options = &options;
  if (options.R.size()) {
    if (options.R.size() != ny || !(options.R.array() > 0.0).all())
      throw ModelError("R must hold one positive variance per output channel");
    data->R = options.R;
  } else if (!options.estimate_R) {
    throw ModelError("a fixed R (estimate_R = false) must be given");
  } else {
    data->R = VectorX::Ones(ny);  // replaced from the residuals at the start values
  }

  // Each estimated variance takes a sample too: a 1-row record has nothing left for the parameters.
  const int n_estimated = simulator.n_parameters() +
                          (options.estimate_R ? static_cast<int>((data->weights.array() > 0.0).count()) : 0);
  if (static_cast<int>(data->row.size()) <= n_estimated)
    throw ModelError("the records are too short: " + std::to_string(data->row.size()) + " valid samples for " +
                     std::to_string(n_estimated) + " estimated values (" + std::to_string(simulator.n_parameters()) +
                     " parameters" + (options.estimate_R ? " and a noise variance per channel)" : ")"));
  OutputErrorLikelihood model(simulator, data);
  EstimationResult result = estimate_by_relaxation(model, theta0, options, progress);
  VectorX r;
  model.residuals(result.theta, r);
  const MatrixX& Y = model.simulated();
  result.Y_model = Y;
  result.residuals = Y_measured - Y;  // NaN stays NaN
  result.R = model.residual_variances().asDiagonal();
  if (!options.estimate_R) result.R = data->R.asDiagonal();
  for (int j = 0; j < ny; ++j)
    result.channels.push_back(channel_statistics(result.residuals.col(j), Y_measured.col(j), Y.col(j),
                                                 options.max_lag));
  return result;
}

EstimationResult estimate_output_error(const OutputErrorProblem& problem, const OutputErrorOptions& options,
                                       const ProgressCallback& progress) {
  if (!problem.simulator) throw ModelError("OutputErrorProblem without a simulator");
  return estimate_output_error(*problem.simulator, problem.Y_measured, problem.theta0, options, progress);
}

}  // namespace alexcore
