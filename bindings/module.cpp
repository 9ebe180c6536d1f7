#include "bindings.hpp"

#include "alexcore/model.hpp"

namespace nb = nanobind;

NB_MODULE(_core, m) {
  m.doc() = "alexcore C++ core: multibody dynamics, constrained DAE, estimation";
  // User callbacks (constraints, force laws) held by C++ objects form reference
  // cycles the Python GC cannot see; they are freed at exit, so the warnings mislead.
  nb::set_leak_warnings(false);
  nb::exception<alexcore::ModelError>(m, "ModelError", PyExc_ValueError);
  nb::exception<alexcore::SimulationError>(m, "SimulationError", PyExc_RuntimeError);
  bind_interrupt(m);
  bind_multibody(m);
  bind_system(m);
  bind_equilibrium(m);
  bind_reconstruction(m);
  bind_serialization(m);
  bind_sensors(m);
  bind_estimation(m);
  bind_flight(m);  // needs the estimator's and the sensors' types
}
