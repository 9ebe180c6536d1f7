// Estimation: the output-error and filter-error estimators, the state-space
// simulator driven by Python callables, and the stacked multi-record simulator.
#include <Python.h>

#include <nanobind/eigen/dense.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include "alexcore/estimation/filter_error.hpp"
#include "alexcore/estimation/linear_filter.hpp"
#include "alexcore/estimation/output_error.hpp"
#include "alexcore/estimation/stacked_simulator.hpp"
#include "alexcore/estimation/state_space.hpp"
#include "alexcore/estimation/statistics.hpp"
#include "bindings.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace alexcore;

namespace {
// f and h are Python callables (t, x, u, p) -> array; called with the GIL held.
// Not clonable: finite differences over a Python model run serially.
class CallbackStateSpaceSystem final : public StateSpaceSystem {
 public:
  CallbackStateSpaceSystem(int nx, int nu, int ny, int np, nb::callable f, nb::callable h)
      : nx_(nx), nu_(nu), ny_(ny), np_(np), f_(std::move(f)), h_(std::move(h)) {}
  int n_states() const override { return nx_; }
  int n_inputs() const override { return nu_; }
  int n_outputs() const override { return ny_; }
  int n_parameters() const override { return np_; }
  void derivatives(double t, const VectorX& x, const VectorX& u, const VectorX& p, VectorX& xdot) override {
    call(f_, t, x, u, p, xdot, nx_, "f");
  }
  void outputs(double t, const VectorX& x, const VectorX& u, const VectorX& p, VectorX& y) override {
    call(h_, t, x, u, p, y, ny_, "h");
  }

 private:
  static void call(const nb::callable& fn, double t, const VectorX& x, const VectorX& u, const VectorX& p,
                   VectorX& out, int n, const char* name) {
    nb::gil_scoped_acquire gil;
    nb::object r = fn(t, x, u, p);
    if (!nb::try_cast<VectorX>(r, out))
      throw ModelError(std::string(name) + " must return a 1-D float array");
    if (out.size() != n)
      throw ModelError(std::string(name) + " returned " + std::to_string(out.size()) + " values, expected " +
                       std::to_string(n));
  }
  int nx_, nu_, ny_, np_;
  nb::callable f_, h_;
};

// Progress from the estimator thread to Python: one call per iteration, with
// Ctrl-C honoured.
ProgressCallback relay(const nb::object& progress) {
  return [progress](const IterationInfo& info) {
    nb::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw nb::python_error();
    if (!progress.is_none()) progress(info);
  };
}

InputInterpolation interpolation_from_name(const std::string& name) {
  if (name == "linear") return InputInterpolation::Linear;
  if (name == "hold") return InputInterpolation::Hold;
  throw ModelError("unknown input interpolation '" + name + "' (linear, hold)");
}

IntegrationOptions integration(int substeps, const std::string& inputs) {
  IntegrationOptions o;
  if (substeps < 1) throw ModelError("substeps must be >= 1");
  o.substeps = substeps;
  o.inputs = interpolation_from_name(inputs);
  return o;
}
}  // namespace

void bind_estimation(nb::module_& m) {
  nb::class_<StateSpaceSystem>(m, "StateSpaceSystem", "dx/dt = f(t, x, u, p), y = h(t, x, u, p) (C++ interface).")
      .def_prop_ro("n_states", &StateSpaceSystem::n_states)
      .def_prop_ro("n_inputs", &StateSpaceSystem::n_inputs)
      .def_prop_ro("n_outputs", &StateSpaceSystem::n_outputs)
      .def_prop_ro("n_parameters", &StateSpaceSystem::n_parameters);
  nb::class_<CallbackStateSpaceSystem, StateSpaceSystem>(m, "CallbackStateSpaceSystem",
                                                         "A StateSpaceSystem whose f and h are Python callables (t, x, u, p) -> array.")
      .def(nb::init<int, int, int, int, nb::callable, nb::callable>(), "n_states"_a, "n_inputs"_a, "n_outputs"_a,
           "n_parameters"_a, "f"_a, "h"_a);

  nb::class_<OutputSimulator>(m, "OutputSimulator", "Simulated outputs for a parameter vector theta.")
      .def_prop_ro("n_parameters", &OutputSimulator::n_parameters)
      .def_prop_ro("n_samples", &OutputSimulator::n_samples)
      .def_prop_ro("n_outputs", &OutputSimulator::n_outputs)
      .def("simulate", [](OutputSimulator& s, const VectorX& theta) {
        MatrixX Y;
        s.simulate(theta, Y);
        return Y;
      }, "theta"_a)
      .def("sensitivities", [](OutputSimulator& s, const VectorX& theta) -> nb::object {
        MatrixX Y;
        std::vector<MatrixX> dY;
        {
          nb::gil_scoped_release release;
          if (!s.sensitivities(theta, Y, dY)) return nb::none();
        }
        return nb::make_tuple(Y, dY);
      }, "theta"_a, "(Y, [dY/dtheta_k]) from the model's own sensitivities, or None if it has none.");
  nb::class_<StateSpaceSimulator, OutputSimulator>(m, "StateSpaceSimulator",
                                                   "One record of a state-space model; theta = [p[free_parameters], x0[free_states]].")
      .def("__init__", [](StateSpaceSimulator* self, std::shared_ptr<StateSpaceSystem> system, const VectorX& t,
                          const MatrixX& U, const VectorX& p, const VectorX& x0, std::vector<int> free_parameters,
                          std::vector<int> free_states, int substeps, const std::string& inputs) {
        new (self) StateSpaceSimulator(std::move(system), StateSpaceRecord{t, U}, p, x0, std::move(free_parameters),
                                       std::move(free_states), integration(substeps, inputs));
      }, "system"_a, "t"_a, "U"_a, "p"_a, "x0"_a, "free_parameters"_a, "free_states"_a, "substeps"_a = 1,
         "inputs"_a = "linear")
      .def("theta", &StateSpaceSimulator::theta);
  nb::class_<StackedSimulator, OutputSimulator>(m, "StackedSimulator", "Several records stacked row-wise; parameters gathered by index.")
      .def(nb::init<int>(), "n_parameters"_a)
      .def("add_record", &StackedSimulator::add_record, "simulator"_a, "theta_index"_a)
      .def_prop_ro("n_records", &StackedSimulator::n_records)
      .def("first_sample", &StackedSimulator::first_sample, "record"_a)
      .def("record_samples", &StackedSimulator::record_samples, "record"_a);

  nb::class_<EstimatorOptions>(m, "EstimatorOptions")
      .def(nb::init<>())
      .def_rw("max_outer_iterations", &EstimatorOptions::max_outer_iterations)
      .def_rw("max_iterations", &EstimatorOptions::max_iterations)
      .def_rw("max_total_iterations", &EstimatorOptions::max_total_iterations)
      .def_rw("tolerance", &EstimatorOptions::tolerance)
      .def_rw("decrement_tolerance", &EstimatorOptions::decrement_tolerance)
      .def_rw("rejected_step_decrement", &EstimatorOptions::rejected_step_decrement)
      .def_rw("speculation_decrement", &EstimatorOptions::speculation_decrement)
      .def_rw("lower", &EstimatorOptions::lower)
      .def_rw("upper", &EstimatorOptions::upper)
      .def_rw("parameter_names", &EstimatorOptions::parameter_names)
      .def_rw("output_names", &EstimatorOptions::output_names)
      .def_rw("sample_times", &EstimatorOptions::sample_times)
      .def_prop_rw("finite_difference",
                   [](const EstimatorOptions& o) { return o.finite_difference == FiniteDifference::Central ? "central" : "forward"; },
                   [](EstimatorOptions& o, const std::string& s) {
                     if (s != "forward" && s != "central") throw ModelError("finite_difference: forward or central");
                     o.finite_difference = s == "central" ? FiniteDifference::Central : FiniteDifference::Forward;
                   })
      .def_rw("fd_step", &EstimatorOptions::fd_step)
      .def_rw("parameter_scale", &EstimatorOptions::parameter_scale)
      .def_rw("n_threads", &EstimatorOptions::n_threads)
      .def_rw("use_sensitivities", &EstimatorOptions::use_sensitivities)
      .def_rw("rank_tolerance", &EstimatorOptions::rank_tolerance)
      .def_rw("correlation_threshold", &EstimatorOptions::correlation_threshold)
      .def_rw("max_lag", &EstimatorOptions::max_lag)
      .def_rw("record_starts", &EstimatorOptions::record_starts)
      .def_rw("bound_max_lag", &EstimatorOptions::bound_max_lag);
  nb::class_<OutputErrorOptions, EstimatorOptions>(m, "OutputErrorOptions")
      .def(nb::init<>())
      .def_rw("weights", &OutputErrorOptions::weights)
      .def_rw("R", &OutputErrorOptions::R)
      .def_rw("estimate_R", &OutputErrorOptions::estimate_R);
  nb::class_<FilterErrorOptions, EstimatorOptions>(m, "FilterErrorOptions")
      .def(nb::init<>())
      .def_rw("R", &FilterErrorOptions::R)
      .def_rw("estimate_R", &FilterErrorOptions::estimate_R)
      .def_rw("process_noise_states", &FilterErrorOptions::process_noise_states)
      .def_rw("process_noise", &FilterErrorOptions::process_noise)
      .def("set_integration", [](FilterErrorOptions& o, int substeps, const std::string& inputs) {
        o.integration = integration(substeps, inputs);
      }, "substeps"_a = 1, "inputs"_a = "linear");

  nb::class_<IterationInfo>(m, "IterationInfo")
      .def_ro("outer", &IterationInfo::outer)
      .def_ro("iteration", &IterationInfo::iteration)
      .def_ro("cost", &IterationInfo::cost)
      .def_ro("step_norm", &IterationInfo::step_norm)
      .def_ro("step_accepted", &IterationInfo::step_accepted)
      .def_ro("decrement", &IterationInfo::decrement)
      .def_ro("theta", &IterationInfo::theta);
  nb::class_<ChannelStatistics>(m, "ChannelStatistics")
      .def_ro("n", &ChannelStatistics::n)
      .def_ro("mean", &ChannelStatistics::mean)
      .def_ro("rms", &ChannelStatistics::rms)
      .def_ro("theil", &ChannelStatistics::theil)
      .def_ro("autocorrelation", &ChannelStatistics::autocorrelation)
      .def_ro("ljung_box", &ChannelStatistics::ljung_box)
      .def_ro("ljung_box_dof", &ChannelStatistics::ljung_box_dof)
      .def_ro("ljung_box_p", &ChannelStatistics::ljung_box_p)
      .def_ro("outside_band", &ChannelStatistics::outside_band);
  nb::class_<CramerRao>(m, "CramerRao")
      .def_ro("std", &CramerRao::std)
      .def_ro("covariance", &CramerRao::covariance)
      .def_ro("correlation", &CramerRao::correlation)
      .def_ro("singular_values", &CramerRao::singular_values)
      .def_ro("rank", &CramerRao::rank)
      .def_ro("rank_deficient", &CramerRao::rank_deficient)
      .def_ro("unidentifiable", &CramerRao::unidentifiable)
      .def_ro("directions", &CramerRao::directions)
      .def_ro("inflation", &CramerRao::inflation)
      .def_ro("corrected_std", &CramerRao::corrected_std)
      .def_ro("corrected_covariance", &CramerRao::corrected_covariance)
      .def_prop_ro("highly_correlated", [](const CramerRao& c) {
        std::vector<std::tuple<int, int, double>> v;
        for (const CorrelatedPair& p : c.highly_correlated) v.emplace_back(p.i, p.j, p.r);
        return v;
      });
  nb::class_<EstimationResult>(m, "EstimationResult")
      .def_ro("theta", &EstimationResult::theta)
      .def_ro("theta0", &EstimationResult::theta0)
      .def_ro("cramer_rao", &EstimationResult::cramer_rao)
      .def_ro("R", &EstimationResult::R)
      .def_ro("process_noise", &EstimationResult::process_noise)
      .def_ro("residuals", &EstimationResult::residuals)
      .def_ro("Y_model", &EstimationResult::Y_model)
      .def_ro("channels", &EstimationResult::channels)
      .def_ro("cost", &EstimationResult::cost)
      .def_ro("cost_initial", &EstimationResult::cost_initial)
      .def_ro("converged", &EstimationResult::converged)
      .def_ro("iterations", &EstimationResult::iterations)
      .def_ro("outer_iterations", &EstimationResult::outer_iterations)
      .def_ro("message", &EstimationResult::message)
      .def_ro("warnings", &EstimationResult::warnings)
      .def_ro("history", &EstimationResult::history);

  m.def("estimate_output_error", [](OutputSimulator& sim, const MatrixX& Y, const VectorX& theta0,
                                    const OutputErrorOptions& options, const nb::object& progress) {
    const ProgressCallback cb = relay(progress);
    nb::gil_scoped_release release;
    return estimate_output_error(sim, Y, theta0, options, cb);
  }, "simulator"_a, "Y_measured"_a, "theta0"_a, "options"_a, "progress"_a = nb::none(),
        "Output-error maximum-likelihood fit (NaN = missing sample).");
  m.def("estimate_filter_error", [](std::shared_ptr<StateSpaceSystem> system, const VectorX& t, const MatrixX& U,
                                    const MatrixX& Y, const VectorX& p, const VectorX& x0,
                                    const std::vector<int>& free_parameters, const FilterErrorOptions& options,
                                    const nb::object& progress) {
    const ProgressCallback cb = relay(progress);
    const StateSpaceRecord record{t, U};
    nb::gil_scoped_release release;
    return estimate_filter_error(system, record, Y, p, x0, free_parameters, options, cb);
  }, "system"_a, "t"_a, "U"_a, "Y_measured"_a, "p"_a, "x0"_a, "free_parameters"_a, "options"_a,
        "progress"_a = nb::none(), "Filter-error (extended Kalman filter) maximum-likelihood fit.");
  m.def("linear_filter_innovations", [](std::vector<int> starts, std::vector<MatrixX> Phi, std::vector<MatrixX> Q,
                                        std::vector<MatrixX> C, const VectorX& R, const MatrixX& Y, const VectorX& x0,
                                        const MatrixX& P0) {
    const PiecewiseLinearModel model{std::move(starts), std::move(Phi), std::move(Q), std::move(C)};
    LinearFilterPass pass;
    {
      nb::gil_scoped_release release;
      pass = linear_filter_innovations(model, R, Y, x0, P0);
    }
    nb::dict d;
    d["innovations"] = pass.innovations;
    d["innovation_variance"] = pass.innovation_variance;
    d["neg_log_likelihood"] = pass.neg_log_likelihood;
    d["n_valid"] = pass.n_valid;
    return d;
  }, "starts"_a, "Phi"_a, "Q"_a, "C"_a, "R"_a, "Y"_a, "x0"_a, "P0"_a,
        "Linear Kalman filter over Y (NaN = missing), its model piecewise in time (segment j: Phi[j], Q[j], "
        "C[j] from sample starts[j] on; one segment: time-invariant): dict innovations, innovation_variance "
        "(diagonal of S), neg_log_likelihood, n_valid.");
  m.def("channel_statistics", &channel_statistics, "residual"_a, "measured"_a, "model"_a, "max_lag"_a = 20,
        "RMS, Theil, autocorrelation and Ljung-Box whiteness of one channel's residuals (NaN = missing).");
  m.def("colored_information", &colored_information, "G"_a, "E"_a, "record_starts"_a, "max_lag"_a = -1,
        "The middle term B of the corrected Cramer-Rao covariance M^-1 B M^-1 (SIDPAC's m_colores): G one "
        "R^-1-weighted sensitivity matrix (samples x parameters) per channel, E the residuals (NaN = missing).");
}
