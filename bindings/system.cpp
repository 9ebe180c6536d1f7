#include <nanobind/eigen/dense.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/map.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/variant.h>
#include <nanobind/stl/vector.h>

#include <tuple>

#include "alexcore/aerodynamics.hpp"
#include "alexcore/algorithms.hpp"
#include "alexcore/dae.hpp"
#include "alexcore/system.hpp"
#include "alexcore/system_builder.hpp"
#include "bindings.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace alexcore;

namespace {
// Each field of SimulationStats, once: bound and listed by to_dict in this order.
template <class Visit>
void for_each_stat(Visit visit) {
  visit("steps", &SimulationStats::steps);
  visit("residual_evals", &SimulationStats::residual_evals);
  visit("jacobian_evals", &SimulationStats::jacobian_evals);
  visit("error_test_fails", &SimulationStats::error_test_fails);
  visit("nonlinear_fails", &SimulationStats::nonlinear_fails);
  visit("wall_s", &SimulationStats::wall_s);
  visit("max_drift_m", &SimulationStats::max_drift_m);
  visit("max_drift_rad", &SimulationStats::max_drift_rad);
}
}  // namespace

void bind_system(nb::module_& m) {
  nb::class_<System>(m, "System", "A tree closed by loop constraints, with force elements, inputs and named parameters.")
      .def(nb::init<>())
      .def("__init__", [](System* s, const Model& model) { new (s) System{model}; }, "model"_a)
      .def_ro("model", &System::model)
      .def_prop_ro("parameter_names", [](const System& s) { return s.parameters.names; })
      .def_prop_ro("parameter_values", [](const System& s) { return s.parameters.values; })
      .def_prop_ro("input_names", [](const System& s) { return s.input_names; })
      .def_prop_ro("n_constraint_rows", &System::n_constraint_rows)
      .def_prop_ro("constraint_names", [](const System& s) {
        std::vector<std::string> n;
        for (const Constraint& c : s.constraints) n.push_back(c.name);
        return n;
      })
      .def_prop_ro("constraint_rows", [](const System& s) {
        std::vector<int> n;
        for (const Constraint& c : s.constraints) n.push_back(c.rows());
        return n;
      })
      .def_prop_ro("force_names", [](const System& s) {
        std::vector<std::string> n;
        for (const auto& f : s.forces) n.push_back(f->name);
        return n;
      })
      .def("add_parameter", [](System& s, const std::string& name, double value) { return s.parameters.add(name, value); })
      .def("parameter_index", [](const System& s, const std::string& name) { return s.parameters.index(name); })
      .def("add_input", [](System& s, const std::string& name) {
        s.input_names.push_back(name);
        return static_cast<int>(s.input_names.size()) - 1;
      })
      .def("input_index", &System::input_index)
      .def("add_element", [](System& s, const std::string& kind, const std::string& name, const ElementFields& fields) {
        SystemBuilder(s).add(kind, name, fields);
      }, "kind"_a, "name"_a, "fields"_a,
         "Adds a constraint or force element of a kind in element_kinds(): fields maps field names to values "
         "(numbers, parameter names, input names, body indices, arrays); those not given take their defaults.")
      .def("add_user_constraint", [](System& s, const std::string& name, int rows,
                                     std::function<VectorX(const VectorX&)> g, std::function<MatrixX(const VectorX&)> G) {
        SystemBuilder(s).add_user_constraint(name, rows, std::move(g), std::move(G));
      }, "name"_a, "rows"_a, "g"_a, "G"_a, "A user-defined holonomic constraint g(q) = 0 with G = dg/dq T(q) (rows x nv). Slow path.")
      .def("set_actuator", [](System& s, const std::vector<std::string>& channels, bool lag, bool play, const FieldValue& tau,
                              const FieldValue& delay, const FieldValue& friction, const FieldValue& k_line) {
        SystemBuilder(s).set_actuator(channels, lag, play, tau, delay, friction, k_line);
      }, "channels"_a, "lag"_a, "play"_a, "tau"_a, "delay"_a, "friction"_a, "k_line"_a,
         "The actuator stage: commands delayed, lagged (lag) and passed through the line-guide play (play).")
      .def("add_user_force", [](System& s, const std::string& name, nb::callable law) {
        // The integrator runs without the GIL: take it for each call of the Python law.
        SystemBuilder(s).add_user_force(name, [law](double t, const VectorX& q, const VectorX& v, const VectorX& u,
                                                    const VectorX& p, MatrixX& F, VectorX& tau) {
          nb::gil_scoped_acquire gil;
          std::tie(F, tau) = nb::cast<std::pair<MatrixX, VectorX>>(law(t, q, v, u, p));
        });
      }, "name"_a, "law"_a,
         "A force law in Python: law(t, q, v, u, p) -> (F (nbodies x 6, body frames), tau (nv)). Slow path, for experiments.")
      .def_prop_ro("n_aux", &System::n_aux);

  nb::class_<InputTable>(m, "InputTable")
      .def("__init__", [](InputTable* t, std::vector<std::string> names, const VectorX& time, const MatrixX& u) {
        new (t) InputTable{std::move(names), time, u};
        t->check();
      }, "names"_a, "t"_a, "u"_a)
      .def_ro("names", &InputTable::names)
      .def_ro("t", &InputTable::t)
      .def_ro("u", &InputTable::u)
      .def("__call__", [](const InputTable& t, double time) { VectorX out; t.eval(time, out); return out; });

  nb::class_<SimulationOptions>(m, "SimulationOptions")
      .def(nb::init<>())
      .def_rw("rtol", &SimulationOptions::rtol)
      .def_rw("atol_q", &SimulationOptions::atol_q)
      .def_rw("atol_v", &SimulationOptions::atol_v)
      .def_rw("max_step", &SimulationOptions::max_step)
      .def_rw("initial_step", &SimulationOptions::initial_step)
      .def_rw("max_steps", &SimulationOptions::max_steps)
      .def_rw("max_wall_s", &SimulationOptions::max_wall_s)
      .def_rw("newton_coefficient", &SimulationOptions::newton_coefficient)
      .def_prop_rw("iteration_matrix",
          [](const SimulationOptions& o) {
            return std::string(o.iteration_matrix == IterationMatrix::Analytic ? "analytic" : "differences");
          },
          [](SimulationOptions& o, const std::string& name) {
            if (name == "analytic") o.iteration_matrix = IterationMatrix::Analytic;
            else if (name == "differences") o.iteration_matrix = IterationMatrix::DifferenceQuotients;
            else throw nb::value_error(("iteration_matrix must be 'analytic' or 'differences', not '" + name + "'").c_str());
          },
          "How IDAS' iteration matrix is made: 'analytic' (multibody derivatives, the force elements "
          "differenced alone) or 'differences' (difference quotients of the whole residual, the reference).");

  // Results as read-only fields, as Pinocchio binds Data: the arrays are views
  // of the C++ result (F order, like Eigen), kept alive by it. lambda is a
  // Python keyword: the multipliers are constraint_forces.
  nb::class_<SimulationStats> stats(m, "SimulationStats", "The integrator's counters of one run (dae.hpp).");
  for_each_stat([&](const char* name, auto field) { stats.def_ro(name, field); });
  stats.def("to_dict", [](const SimulationStats& st) {
    nb::dict d;
    for_each_stat([&](const char* name, auto field) { d[name] = st.*field; });
    return d;
  }, "The fields as a dict, in their order (for JSON).");

  nb::class_<TrajectorySensitivity>(m, "TrajectorySensitivity",
                                    "d(q, v, vdot)/d(one parameter), sampled like the trajectory.")
      .def_ro("q", &TrajectorySensitivity::q)
      .def_ro("v", &TrajectorySensitivity::v)
      .def_ro("vdot", &TrajectorySensitivity::vdot);

  nb::class_<Trajectory>(m, "Trajectory", "A DAE run sampled at the output times (one row per sample).")
      .def_ro("t", &Trajectory::t)
      .def_ro("q", &Trajectory::q, "N x nq")
      .def_ro("v", &Trajectory::v, "N x nv")
      .def_ro("vdot", &Trajectory::vdot, "N x nv")
      .def_ro("z", &Trajectory::z, "N x nz auxiliary states (actuator, filters)")
      .def_ro("constraint_forces", &Trajectory::lambda, "N x nc multipliers lambda, in the units of the constraint rows")
      .def_ro("stats", &Trajectory::stats)
      .def_ro("sensitivities", &Trajectory::sensitivities, "one per requested parameter (sensitivity_parameters)");

  nb::class_<ConsistentState>(m, "ConsistentState", "Initial values satisfying the constraints and the dynamics.")
      .def_ro("q", &ConsistentState::q)
      .def_ro("v", &ConsistentState::v)
      .def_ro("z", &ConsistentState::z)
      .def_ro("vdot", &ConsistentState::vdot)
      .def_ro("zdot", &ConsistentState::zdot)
      .def_ro("constraint_forces", &ConsistentState::lambda, "the multipliers lambda");

  m.def("simulate_dae", [](const System& s, const VectorX& p, const InputTable& in, const VectorX& q0, const VectorX& v0,
                           const VectorX& t_out, const SimulationOptions& opt, const VectorX& z0,
                           const std::vector<int>& sensitivity_parameters) {
    Trajectory tr;
    const SensitivityRequest req{sensitivity_parameters, {}};
    {
      nb::gil_scoped_release release;  // user constraints re-acquire it through nb::callable
      tr = simulate(s, p, in, State{q0, v0, z0}, t_out, opt, req.parameters.empty() ? nullptr : &req);
    }
    return tr;
  }, "system"_a, "params"_a, "inputs"_a, "q0"_a, "v0"_a, "t_out"_a, "options"_a = SimulationOptions(),
     "z0"_a = VectorX(), "sensitivity_parameters"_a = std::vector<int>(),
     "Integrates the DAE from (q0, v0, z0) (z0 empty: auxiliary states at rest) and samples at t_out; with "
     "sensitivity_parameters (indices into params) also d(q, v, vdot)/d(param) ('sensitivities', one each; "
     "(q0, v0, z0) taken as independent of the parameters).");
  m.def("consistent_state", [](const System& s, const VectorX& p, const InputTable& in, double t0, const VectorX& q0, const VectorX& v0) {
    return consistent_state(s, p, in, t0, q0, v0);
  }, "system"_a, "params"_a, "inputs"_a, "t0"_a, "q0"_a, "v0"_a);
  m.def("constraint_residual", [](const System& s, Data& d, const VectorX& q) {
    check_configuration(s.model, q);
    forward_kinematics(s.model, d, q);
    VectorX g;
    constraint_residual(s, d, q, g);
    return g;
  }, "system"_a, "data"_a, "q"_a);
  m.def("constraint_jacobian", [](const System& s, Data& d, const VectorX& q) {
    check_configuration(s.model, q);
    forward_kinematics(s.model, d, q);
    MatrixX G;
    constraint_jacobian(s, d, q, G);
    return G;
  }, "system"_a, "data"_a, "q"_a);
  m.def("potential_of_forces", [](const System& s, Data& d, double t, const VectorX& q, const VectorX& v, const VectorX& u, const VectorX& p) {
    check_configuration(s.model, q);
    return potential_of_forces(s, d, t, q, v, u, p);
  }, "system"_a, "data"_a, "t"_a, "q"_a, "v"_a, "u"_a, "params"_a);
  m.def("lock_relative_motion", &lock_relative_motion, "system"_a, "q_ref"_a);
  m.def("parafoil_parameter_names", &ParafoilAerodynamics::parameter_names);
  nb::enum_<FieldType>(m, "FieldType", "What a field of an element kind holds (system_builder.hpp).")
      .value("body", FieldType::Body)
      .value("body_or_world", FieldType::BodyOrWorld)
      .value("vector", FieldType::Vector)
      .value("rotation", FieldType::Rotation)
      .value("number", FieldType::Number)
      .value("dof", FieldType::Dof)
      .value("param", FieldType::Param)
      .value("input", FieldType::Input)
      .value("gusts", FieldType::Gusts)
      .value("flag", FieldType::Flag)
      .value("numbers", FieldType::Numbers);
  nb::class_<ElementField>(m, "ElementField")
      .def_ro("name", &ElementField::name)
      .def_ro("type", &ElementField::type)
      .def_ro("required", &ElementField::required)
      .def_ro("default", &ElementField::default_value)
      .def_ro("line", &ElementField::line);
  nb::class_<ElementKind>(m, "ElementKind")
      .def_ro("name", &ElementKind::name)
      .def_ro("is_force", &ElementKind::is_force)
      .def_ro("fields", &ElementKind::fields);
  m.def("element_kinds", &element_kinds, nb::rv_policy::reference,
        "Every constraint and force element kind with its fields: the one table the builder, the system text and "
        "the model-file loader read.");
  m.def("locked_configuration", &locked_configuration, "full"_a, "locked"_a, "q"_a);
}
