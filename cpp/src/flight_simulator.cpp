#include "alexcore/flight_simulator.hpp"

#include "alexcore/algorithms.hpp"
#include "alexcore/equilibrium.hpp"

namespace alexcore {

FlightOutputSimulator::FlightOutputSimulator(FlightRecordSetup setup) : s_(std::move(setup)) {
  if (!s_.system) throw ModelError("flight simulator: no system");
  const int np = static_cast<int>(s_.system->parameters.names.size());
  if (s_.parameters.size() != np) throw ModelError("flight simulator: parameter vector has the wrong size");
  for (int i : s_.fitted)
    if (i < 0 || i >= np) throw ModelError("flight simulator: fitted parameter index out of range");
  const int ny = static_cast<int>(sensor_channel_names().size());
  for (int c : s_.channels)
    if (c < 0 || c >= ny) throw ModelError("flight simulator: channel index out of range");
  check_sensor_config(s_.system->model, s_.sensors);
  s_.inputs.check();
}

State FlightOutputSimulator::initial_state(const VectorX& p) const {
  if (!s_.retrim) return s_.x0;
  const Model& m = s_.system->model;
  // Glide trim: the root's position and yaw held, its linear velocity, the
  // rest of its attitude and the internal geometry free.
  SteadyStateProblem pb;
  pb.q = s_.x0.q;
  pb.v = s_.x0.v;
  for (int i = 0; i < m.nv; ++i)
    if (i > 2 && i != 5) pb.free_q.push_back(i);
  pb.free_v = {0, 1, 2};
  pb.t = s_.t_out[0];
  pb.tol = 1e-8;
  pb.max_iterations = 60;
  const SteadyState st = solve_steady_state(*s_.system, p, s_.inputs, pb);
  return State{st.q, st.v, VectorX()};
}

void FlightOutputSimulator::simulate(const VectorX& theta, MatrixX& Y) {
  if (theta.size() != n_parameters()) throw ModelError("flight simulator: theta has the wrong size");
  VectorX p = s_.parameters;
  for (int k = 0; k < n_parameters(); ++k) p[s_.fitted[k]] = theta[k];
  last_ = alexcore::simulate(*s_.system, p, s_.inputs, initial_state(p), s_.t_out, s_.options);
  const MatrixX all = measure_trajectory(s_.system->model, s_.sensors, last_.q, last_.v, last_.vdot);
  Y.resize(n_samples(), n_outputs());
  for (int c = 0; c < n_outputs(); ++c) Y.col(c) = all.col(s_.channels[c]);
}

std::unique_ptr<OutputSimulator> FlightOutputSimulator::clone() const {
  return std::make_unique<FlightOutputSimulator>(s_);
}

}  // namespace alexcore
