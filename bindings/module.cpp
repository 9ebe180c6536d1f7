#include "bindings.hpp"

#include "alexcore/model.hpp"

namespace nb = nanobind;

NB_MODULE(_core, m) {
  m.doc() = "alexcore C++ core: multibody dynamics, constrained DAE, estimation";
  nb::exception<alexcore::ModelError>(m, "ModelError", PyExc_ValueError);
  nb::exception<alexcore::SimulationError>(m, "SimulationError", PyExc_RuntimeError);
  bind_multibody(m);
  bind_estimation(m);
}
