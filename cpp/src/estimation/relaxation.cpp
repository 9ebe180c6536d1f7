#include <algorithm>
#include <cmath>
#include <exception>
#include <sstream>

#include <ceres/ceres.h>

#include "alexcore/estimation/estimator.hpp"
#include "alexcore/model.hpp"

namespace alexcore {

namespace {
constexpr double kEdgeDecrement = 0.5;  // likelihood units

std::string parameter_name(const EstimatorOptions& o, int i) {
  if (static_cast<int>(o.parameter_names.size()) > i) return o.parameter_names[i];
  return "theta[" + std::to_string(i) + "]";
}

// On a bound, with the gradient g of 1/2|r|^2 pushing it outwards.
bool pushed_out(const EstimatorOptions& o, const VectorX& theta, const VectorX& g, int i) {
  return (o.lower.size() && theta[i] <= o.lower[i] && g[i] > 0.0) ||
         (o.upper.size() && theta[i] >= o.upper[i] && g[i] < 0.0);
}

// 1/2 |P r|^2, P the projection onto the columns `free` of J: the decrease of
// 1/2|r|^2 that a Gauss-Newton step in those parameters predicts.
double projected_decrement(const MatrixX& J, const VectorX& r, const std::vector<int>& free) {
  if (free.empty()) return 0.0;
  const MatrixX Jf = J(Eigen::all, free);
  const VectorX x = Jf.colPivHouseholderQr().solve(r);
  return 0.5 * (Jf * x).squaredNorm();
}

// The whole residual vector as one Ceres cost function; Jacobian from the
// model's sensitivities or by finite differences over clones of the model.
class ModelCost final : public ceres::CostFunction {
 public:
  ModelCost(ResidualModel& model, const EstimatorOptions& options, const VectorX& scale)
      : model_(model), options_(options), scale_(scale) {
    set_num_residuals(model.n_residuals());
    mutable_parameter_block_sizes()->push_back(model.n_parameters());
    for (int i = 1; i < options.n_threads; ++i) {
      auto c = model.clone();
      if (!c) {
        clones_.clear();
        break;
      }
      clones_.push_back(std::move(c));
    }
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    if (error) return false;
    try {
      const VectorX theta = Eigen::Map<const VectorX>(parameters[0], model_.n_parameters());
      VectorX r;
      if (jacobians && jacobians[0]) {
        MatrixX J;
        if (!jacobian(theta, r, J)) return reject(theta);
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            jacobians[0], J.rows(), J.cols()) = J;
      } else if (!evaluate(theta, r)) {
        return reject(theta);
      }
      Eigen::Map<VectorX>(residuals, r.size()) = r;
      return true;
    } catch (...) {
      error = std::current_exception();
      return false;
    }
  }

  // r and dr/dtheta at theta; false if not evaluable. A point keeps the r of its first
  // simulation, plain or with sensitivities: the two integrate the states along other steps,
  // and their costs may differ by more than what is left to gain near the optimum
  // (docs/estimation.md, "One cost"). Ceres asks for the Jacobian at the same point more
  // than once, and on a bounded problem its line search asks for the gradient at a trial
  // point before the cost there: reuse both.
  bool jacobian(const VectorX& theta, VectorX& r, MatrixX& J) const {
    if (same(last_J_theta_, theta)) {
      r = last_J_r_;
      J = last_J_;
      return true;
    }
    bool ok;
    if (options_.use_sensitivities && model_.jacobian(theta, r, J))
      ok = r.allFinite() && J.allFinite();
    else
      ok = evaluate(theta, r, false) && residual_jacobian(model_, clones_, theta, r, options_, scale_, J) &&
           J.allFinite();
    if (!ok) return false;
    if (same(last_theta_, theta)) {
      r = last_r_;
    } else {
      last_theta_ = theta;
      last_r_ = r;
    }
    last_J_theta_ = theta;
    last_J_r_ = r;
    last_J_ = J;
    return true;
  }

  // Ceres evaluates the accepted point twice (without, then with the Jacobian): reuse r.
  // While speculating, r comes with the model's sensitivities, kept for the Jacobian.
  bool evaluate(const VectorX& theta, VectorX& r) const { return evaluate(theta, r, speculate); }
  bool evaluate(const VectorX& theta, VectorX& r, bool with_sensitivities) const {
    if (same(last_theta_, theta)) {
      r = last_r_;
      return true;
    }
    MatrixX J;
    if (with_sensitivities && options_.use_sensitivities && model_.jacobian(theta, r, J) && r.allFinite() &&
        J.allFinite()) {
      last_J_theta_ = theta;
      last_J_r_ = r;
      last_J_ = J;
    } else if (!model_.residuals(theta, r) || !r.allFinite()) {
      return false;
    }
    last_theta_ = theta;
    last_r_ = r;
    return true;
  }

  // The residuals change with the noise covariances: forget the cached ones.
  void invalidate() {
    last_theta_.resize(0);
    last_J_theta_.resize(0);
  }

  mutable std::exception_ptr error;
  // Trial points the model could not evaluate, and the last of them: reported, as they
  // may fence the search in where the optimum lies beyond.
  mutable int rejected = 0;
  mutable VectorX last_rejected;
  bool speculate = true;  // the start point's Jacobian is always needed

 private:
  static bool same(const VectorX& a, const VectorX& theta) { return a.size() == theta.size() && a == theta; }
  bool reject(const VectorX& theta) const {
    ++rejected;
    last_rejected = theta;
    return false;
  }

  ResidualModel& model_;
  const EstimatorOptions& options_;
  const VectorX& scale_;
  mutable std::vector<std::unique_ptr<ResidualModel>> clones_;
  mutable VectorX last_theta_, last_r_, last_J_theta_, last_J_r_;
  mutable MatrixX last_J_;
};

class ProgressRelay final : public ceres::IterationCallback {
 public:
  ProgressRelay(ModelCost& cost, const VectorX& theta, double offset, int outer, const EstimatorOptions& options,
                const std::vector<int>& held, int n_held, const ProgressCallback& progress, EstimationResult& result)
      : cost_(cost), theta_(theta), offset_(offset), outer_(outer), tolerance_(0.1 * options.tolerance),
        options_(options), held_(held), n_held_(n_held),
        progress_(progress), result_(result) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (cost_.error) return ceres::SOLVER_ABORT;
    if (s.iteration > 0) ++result_.iterations;
    IterationInfo info;
    info.outer = outer_;
    info.iteration = result_.iterations;
    info.cost = s.cost + offset_;
    info.step_norm = s.step_norm;
    info.step_accepted = s.step_is_successful;
    info.theta = theta_;
    const bool moved = s.iteration == 0 || s.step_is_successful;
    const double speculation = options_.speculation_decrement;
    if ((options_.decrement_tolerance > 0.0 || options_.rejected_step_decrement > 0.0 || speculation > 0.0) && moved)
      info.decrement = decrement();
    // After a rejected step LM's model has just been wrong: no speculation until one is accepted.
    cost_.speculate = moved && speculation > 0.0 && info.decrement > speculation;
    result_.history.push_back(info);
    if (progress_) {
      try {
        progress_(info);
      } catch (...) {
        error = std::current_exception();
        return ceres::SOLVER_ABORT;
      }
    }
    // Converged when an accepted step changes the negative log-likelihood by less than
    // the tolerance (Ceres' own test is relative to 1/2|r|^2, which has an offset here).
    if (s.iteration > 0 && s.step_is_successful &&
        std::abs(s.cost_change) <= tolerance_ * std::max(1.0, std::abs(info.cost)))
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    // Or when no step can gain more than the decrement tolerance: once the cost's own
    // noise exceeds what is left to gain, LM only tries ever shorter steps that the
    // noise rejects (docs/estimation.md, "Convergence").
    if (info.decrement < options_.decrement_tolerance || newly_pinned_) return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    if (moved) current_decrement_ = info.decrement;
    else if (current_decrement_ < options_.rejected_step_decrement) return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    return ceres::SOLVER_CONTINUE;
  }
  std::exception_ptr error;

 private:
  // 1/2 |P r|^2, P the projection onto the free columns of J: neither held nor
  // pushed against their bound (a parameter that reached its bound during this run).
  double decrement() {
    VectorX r;
    MatrixX J;
    try {
      if (!cost_.jacobian(theta_, r, J)) return NAN;
    } catch (...) {  // kept for the caller, as Evaluate does
      cost_.error = std::current_exception();
      return NAN;
    }
    const VectorX g = J.transpose() * r;
    std::vector<int> free;
    for (int i = 0; i < J.cols(); ++i) {
      if (std::find(held_.begin(), held_.end(), i) != held_.end()) continue;
      if (!pushed_out(options_, theta_, g, i)) free.push_back(i);
      // Pinned during this run: end it, so that the next one holds the parameter
      // (Ceres' projected steps at the bound were rejected five times in a row).
      else if (i < n_held_) newly_pinned_ = true;
    }
    return projected_decrement(J, r, free);
  }

  ModelCost& cost_;
  const VectorX& theta_;
  double offset_;
  int outer_;
  double tolerance_;
  const EstimatorOptions& options_;
  const std::vector<int>& held_;
  int n_held_;                  // parameters that may be held (active_bounds)
  bool newly_pinned_ = false;
  double current_decrement_ = NAN;  // at the last accepted point
  const ProgressCallback& progress_;
  EstimationResult& result_;
};

// Parameters on a bound that the gradient of 1/2|r|^2 pushes outwards. They are held
// for the next Levenberg-Marquardt run: Ceres projects a step that leaves the box,
// and with a parameter pinned there the projected steps shrink to nothing. Only
// the first n_held (reported) parameters: noise parameters at their floor are
// better left to Ceres' projected line search (measured on y13aus).
std::vector<int> active_bounds(const ModelCost& cost, const VectorX& theta, const EstimatorOptions& o,
                               int n_held) {
  std::vector<int> active;
  VectorX r;
  MatrixX J;
  if (!cost.jacobian(theta, r, J)) return active;
  const VectorX g = J.transpose() * r;
  for (int i = 0; i < n_held; ++i)
    if (pushed_out(o, theta, g, i)) active.push_back(i);
  return active;
}

void check_bounds(const VectorX& theta0, const EstimatorOptions& o) {
  const int n = static_cast<int>(theta0.size());
  if ((o.lower.size() && o.lower.size() != n) || (o.upper.size() && o.upper.size() != n))
    throw ModelError("bounds must have one entry per estimated parameter (" + std::to_string(n) + ")");
  for (int i = 0; i < n; ++i) {
    const double lo = o.lower.size() ? o.lower[i] : -INFINITY;
    const double hi = o.upper.size() ? o.upper[i] : INFINITY;
    if (!std::isfinite(theta0[i]))
      throw ModelError("start value of " + parameter_name(o, i) + " is not finite");
    if (!(lo <= theta0[i] && theta0[i] <= hi)) {
      std::ostringstream m;
      m << "start value of " << parameter_name(o, i) << " (" << theta0[i]
        << ") is outside its bounds [" << lo << ", " << hi << "]";
      throw ModelError(m.str());
    }
  }
}
}  // namespace

EstimationResult estimate_by_relaxation(LikelihoodModel& model, const VectorX& theta0,
                                        const EstimatorOptions& options,
                                        const ProgressCallback& progress) {
  const int n = model.n_parameters();
  if (theta0.size() != n)
    throw ModelError("theta0 has " + std::to_string(theta0.size()) + " entries, the model estimates " +
                     std::to_string(n));
  check_bounds(theta0, options);
  VectorX scale(n);
  for (int i = 0; i < n; ++i)
    scale[i] = options.parameter_scale.size() == n ? std::abs(options.parameter_scale[i])
                                                   : std::max(std::abs(theta0[i]), 1e-3);

  EstimationResult result;
  result.theta0 = theta0;
  VectorX theta = theta0, r;
  ModelCost cost(model, options, scale);
  if (!cost.evaluate(theta, r))
    throw SimulationError("the model cannot be evaluated at the start values (the simulation diverges)");
  if (model.update_noise(theta)) cost.invalidate();
  if (!cost.evaluate(theta, r))
    throw SimulationError("the model cannot be evaluated at the start values (the simulation diverges)");
  result.cost_initial = 0.5 * r.squaredNorm() + model.cost_offset();
  if (!std::isfinite(result.cost_initial))
    throw SimulationError("the cost at the start values is not finite (a residual or a noise variance overflows)");
  double previous = result.cost_initial;
  result.cost = previous;

  std::string last_run;
  for (int outer = 0; outer < options.max_outer_iterations; ++outer) {
    const int budget = options.max_total_iterations > 0 ? options.max_total_iterations - result.iterations
                                                        : options.max_iterations;
    if (budget <= 0) break;
    result.outer_iterations = outer + 1;
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    problem.AddResidualBlock(&cost, nullptr, theta.data());
    for (int i = 0; i < n; ++i) {
      if (options.lower.size() && std::isfinite(options.lower[i]))
        problem.SetParameterLowerBound(theta.data(), i, options.lower[i]);
      if (options.upper.size() && std::isfinite(options.upper[i]))
        problem.SetParameterUpperBound(theta.data(), i, options.upper[i]);
    }
    const std::vector<int> held = active_bounds(cost, theta, options, model.n_information_parameters());
    if (static_cast<int>(held.size()) == n) {  // every parameter pinned: nothing left to move
      result.converged = true;
      break;
    }
    if (!held.empty()) problem.SetManifold(theta.data(), new ceres::SubsetManifold(n, held));
    ProgressRelay relay(cost, theta, model.cost_offset(), outer, options, held, model.n_information_parameters(),
                        progress, result);
    ceres::Solver::Options so;
    so.minimizer_type = ceres::TRUST_REGION;
    so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = std::min(options.max_iterations, budget);
    so.function_tolerance = 1e-15;
    so.parameter_tolerance = 1e-10;
    so.gradient_tolerance = 1e-12;
    so.logging_type = ceres::SILENT;
    so.update_state_every_iteration = true;
    so.callbacks.push_back(&relay);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    last_run = summary.message;
    if (cost.error) std::rethrow_exception(cost.error);
    if (relay.error) std::rethrow_exception(relay.error);
    if (summary.termination_type == ceres::FAILURE || summary.termination_type == ceres::USER_FAILURE) {
      result.warnings.push_back("Levenberg-Marquardt stopped: " + summary.message);
      break;
    }
    const bool noise_changed = model.update_noise(theta);
    if (noise_changed) cost.invalidate();
    if (!cost.evaluate(theta, r)) throw SimulationError("the model cannot be evaluated at the estimate");
    result.cost = 0.5 * r.squaredNorm() + model.cost_offset();
    const bool settled = (!noise_changed || std::abs(previous - result.cost) <=
                                                options.tolerance * std::max(1.0, std::abs(result.cost))) &&
                         active_bounds(cost, theta, options, model.n_information_parameters()) == held;
    previous = result.cost;
    if (settled && (summary.termination_type == ceres::CONVERGENCE ||
                    summary.termination_type == ceres::USER_SUCCESS)) {
      result.converged = true;
      break;
    }
  }
  result.theta = theta;
  const bool out_of_budget = options.max_total_iterations > 0 && result.iterations >= options.max_total_iterations;
  result.message = (result.converged ? std::string("converged")
                    : out_of_budget  ? "not converged within its budget of " +
                                          std::to_string(options.max_total_iterations) +
                                          " Levenberg-Marquardt iterations"
                                     : "not converged after " + std::to_string(result.outer_iterations) +
                                          " noise updates") +
                   " (last Levenberg-Marquardt run: " + last_run + ")";
  if (!result.converged) result.warnings.push_back(result.message);

  // Cramer-Rao bounds from the whitened measurement residuals at the estimate.
  MatrixX J;
  if (!cost.jacobian(theta, r, J)) throw SimulationError("the Jacobian cannot be evaluated at the estimate");
  if (cost.rejected > 0) {
    std::ostringstream m;
    m << cost.rejected << " trial points could not be evaluated (the simulation failed or its outputs were not "
      << "finite), the last at";
    for (int i = 0; i < n; ++i) m << (i ? ", " : " ") << parameter_name(options, i) << " = " << cost.last_rejected[i];
    // Stopped against them, not at an optimum, when a Gauss-Newton step (off the bounds it
    // pushes against) still promises half a likelihood unit: the optimum lies about a
    // Cramer-Rao std or more beyond, and the std at the edge means nothing.
    const VectorX g = J.transpose() * r;
    std::vector<int> free;
    for (int i = 0; i < n; ++i)
      if (!pushed_out(options, theta, g, i)) free.push_back(i);
    if (result.converged && projected_decrement(J, r, free) > kEdgeDecrement) {
      result.converged = false;
      result.message = "not converged: stopped against parameter values where the model cannot be evaluated";
      result.warnings.push_back(result.message);
    }
    result.warnings.push_back(m.str());
  }
  const int n_info = model.n_information_residuals();
  const MatrixX J_info = J.topLeftCorner(n_info, model.n_information_parameters());
  result.cramer_rao = cramer_rao(J_info, options.rank_tolerance, options.correlation_threshold);
  CramerRao& cr = result.cramer_rao;
  MatrixX B;
  if (model.colored_information(r.head(n_info), J_info, options.record_starts, options.bound_max_lag, B)) {
    cr.corrected_covariance = cr.covariance * B * cr.covariance;
    cr.corrected_std.resize(cr.std.size());
    for (int i = 0; i < cr.std.size(); ++i)
      cr.corrected_std[i] = std::isfinite(cr.std[i]) ? std::sqrt(std::max(cr.corrected_covariance(i, i), 0.0))
                                                     : cr.std[i];
  }
  if (cr.rank_deficient) {
    std::string names;
    for (int i : cr.unidentifiable) names += (names.empty() ? "" : ", ") + parameter_name(options, i);
    result.warnings.push_back("information matrix is rank deficient (rank " + std::to_string(cr.rank) +
                              " of " + std::to_string(model.n_information_parameters()) +
                              "): not identifiable: " + names);
  }
  for (const CorrelatedPair& p : cr.highly_correlated) {
    std::ostringstream m;
    m << "highly correlated: " << parameter_name(options, p.i) << " and " << parameter_name(options, p.j)
      << " (r = " << p.r << ")";
    result.warnings.push_back(m.str());
  }
  for (int i = 0; i < model.n_information_parameters(); ++i) {
    if (options.lower.size() && theta[i] <= options.lower[i])
      result.warnings.push_back(parameter_name(options, i) + " is at its lower bound");
    if (options.upper.size() && theta[i] >= options.upper[i])
      result.warnings.push_back(parameter_name(options, i) + " is at its upper bound");
  }
  return result;
}

}  // namespace alexcore
