// 120 s of a constrained system at 50 Hz output in C++ (no Python in the
// loop): best wall time of 5 runs and the real-time factor, with the analytic
// iteration matrix and with the difference quotients as the baseline. bench/bench_dae.py
// writes the ALEX mechanism's system file and start state and runs this;
// bench/bench_flight.py the flying ALEX's, its trim and maneuver card A.
//   bench_dae SYSTEM_FILE STATE_FILE [DURATION_S [INPUTS_FILE]]
// STATE_FILE: three lines q0, v0, parameter values. INPUTS_FILE: the input
// table (state_file.hpp); without it every input is held at zero.
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "alexcore/dae.hpp"
#include "alexcore/serialization.hpp"
#include "state_file.hpp"

int main(int argc, char** argv) {
  if (argc < 3 || argc > 5) {
    std::fprintf(stderr, "usage: %s SYSTEM_FILE STATE_FILE [DURATION_S [INPUTS_FILE]]\n", argv[0]);
    return 2;
  }
  try {
    const alexcore::System sys = alexcore::read_system_file(argv[1]);
    const double duration = argc > 3 ? std::atof(argv[3]) : 120.0;
    const auto x = read_bench_vectors(argv[2], {{"q0", sys.model.nq}, {"v0", sys.model.nv},
                                                {"parameters", static_cast<int>(sys.parameters.values.size())}});
    alexcore::InputTable inputs;
    inputs.names = sys.input_names;
    inputs.t = Eigen::VectorXd::Zero(1);
    inputs.u = Eigen::MatrixXd::Zero(1, static_cast<int>(sys.input_names.size()));
    if (argc > 4) {
      const BenchInputs table = read_bench_inputs(argv[4]);
      if (table.names != sys.input_names) throw std::runtime_error(std::string(argv[4]) + ": not the system's inputs");
      inputs.t = table.t;
      inputs.u = table.u;
    }
    const int n = static_cast<int>(duration / 0.02 + 0.5) + 1;
    const Eigen::VectorXd t_out = Eigen::VectorXd::LinSpaced(n, 0.0, 0.02 * (n - 1));
    alexcore::State x0{x[0], x[1], {}};
    // The analytic iteration matrix, then the difference quotients of the whole residual as the baseline.
    double wall[2];
    for (const auto method : {alexcore::IterationMatrix::Analytic, alexcore::IterationMatrix::DifferenceQuotients}) {
      alexcore::SimulationOptions opt;
      opt.iteration_matrix = method;
      alexcore::SimulationStats best;
      best.wall_s = 1e300;
      for (int k = 0; k < 5; ++k) {
        const alexcore::Trajectory tr = alexcore::simulate(sys, x[2], inputs, x0, t_out, opt);
        if (tr.stats.wall_s < best.wall_s) best = tr.stats;
      }
      const bool analytic = method == alexcore::IterationMatrix::Analytic;
      wall[analytic ? 0 : 1] = best.wall_s;
      std::printf("alexcore C++ IDAS, %s iteration matrix: %.3f s wall for %.0f s, real-time factor %.0f, %ld steps, "
                  "%ld residuals, %ld Jacobians, %ld error-test and %ld nonlinear failures, drift %.1e m\n",
                  analytic ? "analytic" : "difference-quotient", best.wall_s, t_out[n - 1], t_out[n - 1] / best.wall_s,
                  best.steps, best.residual_evals, best.jacobian_evals, best.error_test_fails, best.nonlinear_fails,
                  best.max_drift_m);
    }
    std::printf("analytic / difference-quotient wall time: %.2f\n", wall[0] / wall[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_dae: %s\n", e.what());
    return 1;
  }
  return 0;
}
