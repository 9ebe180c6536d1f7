// A C++ linear state-space model recovered by output error (serial and with
// parallel finite differences over clones), over two stacked records, and by
// filter error with process noise; Cramer-Rao rank handling; chi-square.
#include <algorithm>
#include <cmath>
#include <limits>
#include <functional>
#include <random>
#include <utility>

#include <gtest/gtest.h>

#include "alexcore/estimation/filter_error.hpp"
#include "alexcore/estimation/output_error.hpp"
#include "alexcore/estimation/stacked_simulator.hpp"
#include "alexcore/estimation/state_space.hpp"

using namespace alexcore;

namespace {
// Short-period motion: x = [alpha, q], u = [elevator], y = [alpha, q, qdot];
// p = [Za, Ma, Mq, Mde].
class ShortPeriod final : public StateSpaceSystem {
 public:
  int n_states() const override { return 2; }
  int n_inputs() const override { return 1; }
  int n_outputs() const override { return 3; }
  int n_parameters() const override { return 4; }
  void derivatives(double, const VectorX& x, const VectorX& u, const VectorX& p, VectorX& xdot) override {
    xdot.resize(2);
    xdot << p[0] * x[0] + x[1], p[1] * x[0] + p[2] * x[1] + p[3] * u[0];
  }
  void outputs(double t, const VectorX& x, const VectorX& u, const VectorX& p, VectorX& y) override {
    VectorX xdot;
    derivatives(t, x, u, p, xdot);
    y.resize(3);
    y << x[0], x[1], xdot[1];
  }
  std::unique_ptr<StateSpaceSystem> clone() const override { return std::make_unique<ShortPeriod>(); }
};

const VectorX kTrue = (VectorX(4) << -1.2, -4.0, -1.5, -6.0).finished();
const VectorX kNoise = (VectorX(3) << 2e-3, 4e-3, 2e-2).finished();

StateSpaceRecord doublet(double amplitude) {
  StateSpaceRecord r;
  const int N = 400;
  r.t = VectorX::LinSpaced(N, 0.0, 0.05 * (N - 1));
  r.U = MatrixX::Zero(N, 1);
  for (int k = 0; k < N; ++k) {
    const double t = r.t[k];
    r.U(k, 0) = (t > 1.0 && t < 2.0) ? amplitude : (t >= 2.0 && t < 3.0) ? -amplitude : 0.0;
  }
  return r;
}

MatrixX measure(const StateSpaceRecord& rec, unsigned seed, const VectorX& x0 = VectorX::Zero(2)) {
  ShortPeriod sys;
  MatrixX Y;
  simulate_state_space(sys, rec, kTrue, x0, {}, Y);
  std::mt19937 gen(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < Y.rows(); ++k)
    for (int j = 0; j < Y.cols(); ++j) Y(k, j) += kNoise[j] * n(gen);
  return Y;
}

void expect_recovered(const EstimationResult& r) {
  ASSERT_TRUE(r.converged) << r.message;
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(std::abs(r.theta[i] - kTrue[i]), 4.0 * r.cramer_rao.std[i]) << "parameter " << i;
    EXPECT_GT(r.cramer_rao.std[i], 0.0);
  }
  EXPECT_LT(r.cost, r.cost_initial);
  EXPECT_FALSE(r.cramer_rao.rank_deficient);
}
}  // namespace

TEST(OutputError, RecoversShortPeriodDerivativesSerialAndParallel) {
  const StateSpaceRecord rec = doublet(0.05);
  const MatrixX Y = measure(rec, 7);
  const VectorX theta0 = 1.3 * kTrue;
  EstimationResult results[2];
  for (int threads : {1, 2}) {
    StateSpaceSimulator sim(std::make_shared<ShortPeriod>(), rec, theta0, VectorX::Zero(2), {0, 1, 2, 3}, {});
    OutputErrorOptions o;
    o.n_threads = threads;
    int calls = 0;
    results[threads - 1] = estimate_output_error(sim, Y, theta0, o, [&](const IterationInfo&) { ++calls; });
    expect_recovered(results[threads - 1]);
    EXPECT_GT(calls, 2);
  }
  // Parallel finite differences compute the same thing.
  EXPECT_LT((results[0].theta - results[1].theta).norm(), 1e-8 * results[0].theta.norm());
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(std::sqrt(results[0].R(j, j)), kNoise[j], 0.15 * kNoise[j]);
}

TEST(OutputError, StackedRecordsSharedParametersAndPerRecordInitialState) {
  auto sys = std::make_shared<ShortPeriod>();
  const StateSpaceRecord a = doublet(0.05), b = doublet(-0.03);
  const VectorX theta0 = 1.2 * kTrue;
  // Record b starts from alpha = 0.02, estimated per record.
  const MatrixX Yb = measure(b, 3, (VectorX(2) << 0.02, 0.0).finished());
  StackedSimulator stacked(4 + 2);  // shared derivatives, alpha0 of each record
  stacked.add_record(std::make_shared<StateSpaceSimulator>(sys, a, theta0, VectorX::Zero(2), std::vector<int>{0, 1, 2, 3},
                                                           std::vector<int>{0}), {0, 1, 2, 3, 4});
  stacked.add_record(std::make_shared<StateSpaceSimulator>(sys, b, theta0, VectorX::Zero(2), std::vector<int>{0, 1, 2, 3},
                                                           std::vector<int>{0}), {0, 1, 2, 3, 5});
  MatrixX Y(stacked.n_samples(), 3);
  Y << measure(a, 11), Yb;
  Y(10, 1) = NAN;  // a missing sample is skipped
  VectorX t0(6);
  t0 << theta0, 0.0, 0.0;
  OutputErrorOptions o;
  o.lower = VectorX::Constant(6, -20.0);
  o.upper = VectorX::Constant(6, 20.0);
  EstimationResult r = estimate_output_error(stacked, Y, t0, o);
  expect_recovered(r);
  EXPECT_NEAR(r.theta[5], 0.02, 4.0 * r.cramer_rao.std[5]);
  EXPECT_NEAR(r.theta[4], 0.0, 4.0 * r.cramer_rao.std[4]);
  EXPECT_TRUE(std::isnan(r.residuals(10, 1)));
  EXPECT_EQ(r.channels[1].n, stacked.n_samples() - 1);
}

TEST(OutputError, StartOutsideBoundsAndEmptyChannelAreModelErrors) {
  const StateSpaceRecord rec = doublet(0.05);
  MatrixX Y = measure(rec, 1);
  StateSpaceSimulator sim(std::make_shared<ShortPeriod>(), rec, kTrue, VectorX::Zero(2), {0, 1, 2, 3}, {});
  OutputErrorOptions o;
  o.lower = VectorX::Constant(4, 0.0);
  EXPECT_THROW(estimate_output_error(sim, Y, kTrue, o), ModelError);
  Y.col(2).setConstant(NAN);
  EXPECT_THROW(estimate_output_error(sim, Y, kTrue, OutputErrorOptions{}), ModelError);
}

TEST(FilterError, RecoversDerivativesUnderProcessNoise) {
  StateSpaceRecord rec = doublet(0.05);
  // Turbulence: white process noise on q, integrated with the same RK4 steps.
  ShortPeriod sys;
  std::mt19937 gen(5);
  std::normal_distribution<double> n(0.0, 1.0);
  const double Fq = 0.02, dt = 0.05;
  MatrixX Y(rec.t.size(), 3);
  VectorX x = VectorX::Zero(2), y;
  for (int k = 0; k < rec.t.size(); ++k) {
    if (k > 0) {
      propagate_state(sys, rec.t[k - 1], dt, rec.U.row(k - 1).transpose(), rec.U.row(k).transpose(), kTrue, {}, x);
      x[1] += Fq * std::sqrt(dt) * n(gen);
    }
    sys.outputs(rec.t[k], x, rec.U.row(k).transpose(), kTrue, y);
    for (int j = 0; j < 3; ++j) Y(k, j) = y[j] + kNoise[j] * n(gen);
  }
  FilterErrorOptions o;
  o.process_noise_states = {1};
  ShortPeriod model;  // owned by the caller
  EstimationResult r = estimate_filter_error(model, rec, Y, 1.2 * kTrue, VectorX::Zero(2), {0, 1, 2, 3}, o);
  expect_recovered(r);
  EXPECT_NEAR(r.process_noise[1], Fq, 0.5 * Fq);
  EXPECT_EQ(r.process_noise[0], 0.0);
}

TEST(CramerRao, RankDeficientInformationIsFlaggedNotInverted) {
  MatrixX J(50, 3);
  for (int i = 0; i < 50; ++i) J.row(i) << std::sin(0.1 * i), 2.0 * std::sin(0.1 * i), std::cos(0.3 * i);
  const CramerRao cr = cramer_rao(J, 1e-8, 0.9);
  EXPECT_TRUE(cr.rank_deficient);
  EXPECT_EQ(cr.rank, 2);
  EXPECT_TRUE(std::isinf(cr.std[0]) && std::isinf(cr.std[1]));
  EXPECT_TRUE(std::isfinite(cr.std[2]) && cr.std[2] > 0.0);
  ASSERT_EQ(cr.highly_correlated.size(), 1u);
  EXPECT_GT(std::abs(cr.highly_correlated[0].r), 0.99);
}

TEST(Statistics, ChiSquareSurvivalAndWhiteness) {
  EXPECT_NEAR(chi_square_sf(3.841458820694124, 1), 0.05, 1e-9);
  EXPECT_NEAR(chi_square_sf(31.410432844230918, 20), 0.05, 1e-9);
  std::mt19937 gen(2);
  std::normal_distribution<double> n(0.0, 1.0);
  VectorX white(2000), coloured(2000), zero = VectorX::Zero(2000);
  double c = 0.0;
  for (int k = 0; k < 2000; ++k) {
    white[k] = n(gen);
    c = 0.9 * c + white[k];
    coloured[k] = c;
  }
  const ChannelStatistics w = channel_statistics(white, white, zero, 20);
  const ChannelStatistics s = channel_statistics(coloured, coloured, zero, 20);
  EXPECT_GT(w.ljung_box_p, 0.001);
  EXPECT_LT(s.ljung_box_p, 1e-10);
  EXPECT_NEAR(s.autocorrelation[0], 0.9, 0.05);
  EXPECT_NEAR(w.theil, 1.0, 1e-12);  // model output zero: Theil's U is 1
}

namespace {
// y = a exp(-b t) with its own sensitivities: the estimator must use them.
class Decay final : public OutputSimulator {
 public:
  int n_parameters() const override { return 2; }
  int n_samples() const override { return 50; }
  int n_outputs() const override { return 1; }
  void simulate(const VectorX& th, MatrixX& Y) override {
    ++simulations;
    simulation_points.push_back(th);
    runs.emplace_back(th, false);
    outputs(th, Y);
  }
  bool sensitivities(const VectorX& th, MatrixX& Y, std::vector<MatrixX>& dY) override {
    ++sensitivity_calls;
    sensitivity_points.push_back(th);
    runs.emplace_back(th, true);
    outputs(th, Y);
    Y.array() += sensitivity_offset;
    dY.assign(2, MatrixX(50, 1));
    for (int k = 0; k < 50; ++k) {
      const double t = 0.1 * k, e = std::exp(-th[1] * t);
      dY[0](k, 0) = e;
      dY[1](k, 0) = -th[0] * t * e;
    }
    return true;
  }
  int simulations = 0, sensitivity_calls = 0;
  double sensitivity_offset = 0.0;  // added to the outputs of a sensitivity run
  std::vector<VectorX> simulation_points, sensitivity_points;
  std::vector<std::pair<VectorX, bool>> runs;  // every run in order: theta, with sensitivities

  static void outputs(const VectorX& th, MatrixX& Y) {
    Y.resize(50, 1);
    for (int k = 0; k < 50; ++k) Y(k, 0) = th[0] * std::exp(-th[1] * 0.1 * k);
  }
};
// Measurements of a = 2, b = 0.7 with noise 0.01 (seeded); the counters reset.
MatrixX noisy_decay(Decay& sim, unsigned seed) {
  MatrixX Y;
  sim.simulate((VectorX(2) << 2.0, 0.7).finished(), Y);
  std::mt19937 gen(seed);
  std::normal_distribution<double> n(0.0, 0.01);
  for (int k = 0; k < 50; ++k) Y(k, 0) += n(gen);
  sim.simulations = 0;
  sim.simulation_points.clear();
  return Y;
}
}  // namespace

TEST(OutputError, UsesTheSimulatorsOwnSensitivities) {
  Decay sim;
  const MatrixX Y = noisy_decay(sim, 9);
  OutputErrorOptions o;
  const EstimationResult r = estimate_output_error(sim, Y, (VectorX(2) << 1.0, 0.3).finished(), o);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_GT(sim.sensitivity_calls, 2);
  // No finite differences: one simulation per residual evaluation or sensitivity call.
  EXPECT_LT(sim.simulations, 4 * (r.iterations + 4));
  EXPECT_NEAR(r.theta[0], 2.0, 4.0 * r.cramer_rao.std[0]);
  EXPECT_NEAR(r.theta[1], 0.7, 4.0 * r.cramer_rao.std[1]);
}

TEST(OutputError, ANoiseUpdateReweightsTheSensitivitiesInsteadOfSimulatingThemAgain) {
  Decay sim;
  const MatrixX Y = noisy_decay(sim, 3);
  OutputErrorOptions o;  // R estimated: every noise update restarts Levenberg-Marquardt at the same estimate
  const EstimationResult r = estimate_output_error(sim, Y, (VectorX(2) << 1.0, 0.3).finished(), o);
  ASSERT_TRUE(r.converged) << r.message;
  ASSERT_GT(r.outer_iterations, 1);
  for (size_t i = 0; i < sim.sensitivity_points.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      EXPECT_NE(sim.sensitivity_points[i], sim.sensitivity_points[j]) << "sensitivities " << j << " and " << i;
}

TEST(OutputError, FarFromTheOptimumATrialPointIsSimulatedTogetherWithItsSensitivities) {
  auto simulated_too = [](const Decay& sim) {  // points simulated plainly and given sensitivities as well
    int n = 0;
    for (const VectorX& s : sim.sensitivity_points)
      n += static_cast<int>(std::count(sim.simulation_points.begin(), sim.simulation_points.end(), s));
    return n;
  };
  EstimationResult results[2];
  int duplicates[2], runs[2];
  for (int k = 0; k < 2; ++k) {
    Decay sim;
    const MatrixX Y = noisy_decay(sim, 5);
    OutputErrorOptions o;
    o.R = VectorX::Constant(1, 1e-4);
    o.estimate_R = false;
    o.decrement_tolerance = 0.05;
    o.speculation_decrement = k == 0 ? 0.0 : 1.0;  // off, then on while the decrement exceeds 1
    results[k] = estimate_output_error(sim, Y, (VectorX(2) << 1.0, 0.3).finished(), o);
    ASSERT_TRUE(results[k].converged) << results[k].message;
    // The last simulation gives the estimate's outputs, after the fit (the flight simulator
    // answers it from its last run).
    ASSERT_EQ(sim.simulation_points.back(), results[k].theta);
    sim.simulation_points.pop_back();
    duplicates[k] = simulated_too(sim);
    runs[k] = sim.simulations + sim.sensitivity_calls;
  }
  // Off: each accepted trial point is simulated, then given its sensitivities (the start point is not).
  EXPECT_GT(duplicates[0], 0);
  EXPECT_EQ(duplicates[1], 0);
  EXPECT_LT(runs[1], runs[0]);
  EXPECT_LT((results[1].theta - results[0].theta).norm(), 1e-10);
}

TEST(OutputError, EveryPointKeepsTheCostOfItsFirstSimulation) {
  // A sensitivity run whose outputs are off by a little, as the flight's (it integrates the
  // states along other steps): a point's cost must stay that of its first run, plain or with
  // sensitivities, or trial points next to it are judged against another cost. Unbounded,
  // trial points are simulated plainly first; bounded, Ceres' line search asks for their
  // gradient first.
  for (const bool bounded : {false, true}) {
    Decay sim;
    const MatrixX Y = noisy_decay(sim, 5);
    sim.sensitivity_offset = 0.003;  // a third of the noise, on every sample
    OutputErrorOptions o;
    o.R = VectorX::Constant(1, 1e-4);
    o.estimate_R = false;
    o.decrement_tolerance = 0.05;
    if (bounded) {
      o.lower = VectorX::Constant(2, 0.0);
      o.upper = VectorX::Constant(2, 10.0);
    }
    const EstimationResult r = estimate_output_error(sim, Y, (VectorX(2) << 1.0, 0.3).finished(), o);
    ASSERT_TRUE(r.converged) << r.message;
    const std::vector<std::pair<VectorX, bool>>& runs = sim.runs;
    auto cost = [&](const VectorX& theta, bool sensitivities) {  // -log L without the 2 pi term
      MatrixX Yr;
      Decay::outputs(theta, Yr);
      if (sensitivities) Yr.array() += sim.sensitivity_offset;
      return 0.5 * (Y - Yr).squaredNorm() / 1e-4 + 0.5 * 50 * std::log(1e-4);
    };
    int plain_first = 0, sensitivities_first = 0;
    for (const IterationInfo& it : r.history) {
      if (!it.step_accepted) continue;
      const auto first = std::find_if(runs.begin(), runs.end(), [&](const auto& x) { return x.first == it.theta; });
      ASSERT_NE(first, runs.end()) << "iteration " << it.iteration;
      EXPECT_NEAR(it.cost, cost(it.theta, first->second), 1e-9) << "iteration " << it.iteration << ", bounded " << bounded;
      ++(first->second ? sensitivities_first : plain_first);
    }
    // Nor is a point simulated plainly once its sensitivities have been run (which would give
    // it a second cost); the last run is the estimate's outputs, after the fit.
    for (size_t i = 0; i < runs.size(); ++i)
      for (size_t k = i + 1; runs[i].second && k + 1 < runs.size(); ++k)
        EXPECT_FALSE(!runs[k].second && runs[k].first == runs[i].first) << "run " << k << ", bounded " << bounded;
    // Both kinds of first run occur: the start has its sensitivities run first (always needed).
    EXPECT_GT(sensitivities_first, 0) << "bounded " << bounded;
    if (!bounded) EXPECT_GT(plain_first, 1);
    if (bounded) EXPECT_GT(sensitivities_first, 1);
  }
}

namespace {
// The short-period doublet fitted from 1.3 x the truth, R fixed at the noise, with options set.
EstimationResult fit_short_period(const std::function<void(OutputErrorOptions&)>& set) {
  const StateSpaceRecord rec = doublet(0.05);
  const MatrixX Y = measure(rec, 11);
  const VectorX theta0 = 1.3 * kTrue;
  StateSpaceSimulator sim(std::make_shared<ShortPeriod>(), rec, theta0, VectorX::Zero(2), {0, 1, 2, 3}, {});
  OutputErrorOptions o;
  o.R = kNoise.cwiseAbs2();
  o.estimate_R = false;
  set(o);
  return estimate_output_error(sim, Y, theta0, o);
}
}  // namespace

TEST(OutputError, GaussNewtonDecrementEndsTheRunWithoutMovingTheEstimate) {
  EstimationResult results[2];
  for (int k = 0; k < 2; ++k) {
    results[k] = fit_short_period([&](OutputErrorOptions& o) {
      o.tolerance = 1e-12;  // the plain run goes on to the parameter tolerance
      o.decrement_tolerance = k == 0 ? 0.0 : 0.05;
    });
    ASSERT_TRUE(results[k].converged) << results[k].message;
  }
  const EstimationResult &plain = results[0], &dec = results[1];
  EXPECT_LE(dec.iterations, plain.iterations);
  EXPECT_TRUE(std::isnan(plain.history.back().decrement));
  EXPECT_LT(dec.history.back().decrement, 0.05);
  EXPECT_GT(dec.history.front().decrement, 1.0);  // far from the optimum at the start
  for (int i = 0; i < 4; ++i)
    EXPECT_LT(std::abs(dec.theta[i] - plain.theta[i]), 0.3 * plain.cramer_rao.std[i]) << "parameter " << i;
}

TEST(OutputError, TheIterationBudgetCountsOverAllLevenbergMarquardtRuns) {
  // R fixed: a run that ends at its max_iterations is followed by another, so only the
  // budget bounds the fit as a whole.
  EstimationResult results[2];
  for (int k = 0; k < 2; ++k)
    results[k] = fit_short_period([&](OutputErrorOptions& o) {
      o.max_iterations = 2;
      o.max_total_iterations = k == 0 ? 0 : 3;
    });
  const EstimationResult &open = results[0], &budget = results[1];
  ASSERT_TRUE(open.converged) << open.message;
  ASSERT_GT(open.iterations, 3);
  ASSERT_GT(open.outer_iterations, 1);
  EXPECT_FALSE(budget.converged);
  EXPECT_EQ(budget.iterations, 3);
  EXPECT_EQ(budget.outer_iterations, 2);  // 2 + 1
  EXPECT_NE(budget.message.find("budget of 3 Levenberg-Marquardt iterations"), std::string::npos) << budget.message;
  EXPECT_GT((budget.theta - 1.3 * kTrue).norm(), 0.0);
}

// The corrected Cramer-Rao middle term against SIDPAC's double loop over all sample pairs.
TEST(Statistics, ColoredInformationEqualsTheDoubleSumOverSamplePairs) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n01;
  const int N = 60, nc = 2, np = 3;
  std::vector<MatrixX> G(nc, MatrixX(N, np));
  MatrixX E(N, nc);
  for (int c = 0; c < nc; ++c)
    for (int k = 0; k < N; ++k) {
      E(k, c) = n01(rng) + (k ? 0.7 * E(k - 1, c) : 0.0);
      for (int p = 0; p < np; ++p) G[c](k, p) = n01(rng);
    }
  E(5, 1) = std::numeric_limits<double>::quiet_NaN();
  G[1].row(5).setZero();
  auto r = [&](int a, int b, int m) {  // unbiased E[e_a(k) e_b(k + m)]
    double s = 0.0;
    int pairs = 0;
    for (int k = std::max(0, -m); k < std::min(N, N - m); ++k)
      if (std::isfinite(E(k, a)) && std::isfinite(E(k + m, b))) {
        s += E(k, a) * E(k + m, b);
        ++pairs;
      }
    return pairs ? s / pairs : 0.0;
  };
  MatrixX expected = MatrixX::Zero(np, np);
  for (int k = 0; k < N; ++k)
    for (int l = 0; l < N; ++l)
      for (int a = 0; a < nc; ++a)  // Rvv diagonal, as the likelihood's R
        expected += G[a].row(k).transpose() * r(a, a, l - k) * G[a].row(l);
  const MatrixX B = colored_information(G, E, {}, 0);
  EXPECT_LT((B - expected).cwiseAbs().maxCoeff(), 1e-10 * expected.cwiseAbs().maxCoeff());
  EXPECT_THROW(colored_information(G, E, {N}, 0), ModelError);
}
