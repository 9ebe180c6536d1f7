#include <nanobind/eigen/dense.h>
#include <nanobind/stl/vector.h>

#include "alexcore/aerodynamics.hpp"
#include "alexcore/equilibrium.hpp"
#include "bindings.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace alexcore;

void bind_equilibrium(nb::module_& m) {
  nb::class_<SteadyState>(m, "SteadyState", "A steady state (v' = 0, g = 0, G v = 0), read-only like Trajectory.")
      .def_ro("q", &SteadyState::q)
      .def_ro("v", &SteadyState::v)
      .def_ro("constraint_forces", &SteadyState::lambda, "the multipliers lambda")
      .def_ro("residual", &SteadyState::residual, "max |residual| (N, N m) of the dynamics rows")
      .def_ro("iterations", &SteadyState::iterations);

  m.def("solve_steady_state", [](const System& s, const VectorX& p, const InputTable& in, const VectorX& q, const VectorX& v,
                                 std::vector<int> free_q, std::vector<int> free_v, double t, double tol, int max_iterations) {
    SteadyStateProblem pb{q, v, std::move(free_q), std::move(free_v), t, tol, max_iterations};
    return solve_steady_state(s, p, in, pb);
  }, "system"_a, "params"_a, "inputs"_a, "q"_a, "v"_a, "free_q"_a = std::vector<int>(), "free_v"_a = std::vector<int>(),
     "t"_a = 0.0, "tol"_a = 1e-10, "max_iterations"_a = 100,
     "Steady state (v' = 0, g = 0, G v = 0) by Levenberg-Marquardt over the free unknowns and lambda.");
  m.def("glide_trim", [](const System& s, const VectorX& p, const InputTable& in, const VectorX& q, const VectorX& v,
                         double t, int max_iterations) {
    return glide_trim(s, p, in, q, v, t, max_iterations);
  }, "system"_a, "params"_a, "inputs"_a, "q"_a, "v"_a, "t"_a = 0.0, "max_iterations"_a = 200,
     "Glide trim: the steady state with the root's position and yaw held, its linear velocity, the rest of its "
     "attitude and the internal geometry free.");
  m.def("air_data", [](const System& s, const VectorX& p, const InputTable& in, double t, const VectorX& q,
                       const VectorX& v) {
    const ParafoilAerodynamics::AirData a = canopy_air_data(s, p, in, t, q, v);
    nb::dict d;
    d["V"] = a.V; d["alpha"] = a.alpha; d["beta"] = a.beta; d["qbar"] = a.qbar; d["rho"] = a.rho;
    d["delta_s"] = a.delta_s; d["delta_a"] = a.delta_a; d["rates"] = a.rates; d["va"] = a.va; d["wind"] = a.wind;
    return d;
  }, "system"_a, "params"_a, "inputs"_a, "t"_a, "q"_a, "v"_a,
     "The canopy's air data: airspeed V, alpha, beta [rad], qbar, rho, delta_s, delta_a, rates and air velocity va "
     "(canopy axes), wind (world).");
  m.def("linearize", [](const System& s, const VectorX& p, const InputTable& in, double t, const VectorX& q,
                        const VectorX& v, const MatrixX& near) {
    const Linearization lin = linearize(s, p, in, t, q, v, near);
    nb::dict d;
    d["A"] = lin.A; d["N"] = lin.N; d["max_error"] = lin.max_error;
    return d;
  }, "system"_a, "params"_a, "inputs"_a, "t"_a, "q"_a, "v"_a, "near"_a = MatrixX(),
     "Linearised dynamics x' = A x in reduced coordinates (q = q* (+) N y, v = v* + N y'), Ridders' differences; "
     "near: a basis N should stay closest to (linearisations along a trajectory).");
  m.def("constrained_accelerations", [](const System& s, const VectorX& p, const VectorX& u, double t, const VectorX& q, const VectorX& v) {
    VectorX vd, lam;
    const VectorX z = VectorX::Zero(s.n_aux());  // filters at rest
    constrained_accelerations(s, p, u, t, q, v, z.data(), vd, lam);
    return nb::make_tuple(vd, lam);
  }, "system"_a, "params"_a, "u"_a, "t"_a, "q"_a, "v"_a);
}
