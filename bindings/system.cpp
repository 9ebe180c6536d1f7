#include <nanobind/eigen/dense.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>


#include "alexcore/aerodynamics.hpp"
#include "alexcore/algorithms.hpp"
#include "alexcore/dae.hpp"
#include "alexcore/system.hpp"
#include "bindings.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace alexcore;

namespace {
// A number or a parameter name.
ParamRef param_ref(const System& sys, nb::handle h) {
  ParamRef r;
  if (nb::isinstance<nb::str>(h))
    r.index = sys.parameters.index(nb::cast<std::string>(h));
  else
    r.value = nb::cast<double>(h);
  return r;
}
void check_body_or_world(const System& sys, int body, const std::string& who) {
  if (body < -1 || body >= sys.model.nbodies()) throw ModelError(who + ": body index out of range");
}
template <class E>
void add_force(System& s, std::shared_ptr<E> e) {
  s.forces.push_back(std::move(e));
}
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
      .def("add_coincident", [](System& s, const std::string& name, int ba, const Vector3& pa, int bb, const Vector3& pb) {
        check_body_or_world(s, ba, name);
        check_body_or_world(s, bb, name);
        if (ba == bb) throw ModelError("constraint '" + name + "': both points are on the same body");
        Constraint c;
        c.name = name;
        Primitive p{PrimitiveType::Coincident};
        p.body_a = ba; p.a = pa; p.body_b = bb; p.b = pb;
        c.parts.push_back(p);
        s.constraints.push_back(c);
      }, "name"_a, "body_a"_a, "point_a"_a, "body_b"_a, "point_b"_a)
      .def("add_distance", [](System& s, const std::string& name, int ba, const Vector3& pa, int bb, const Vector3& pb, double length) {
        check_body_or_world(s, ba, name);
        check_body_or_world(s, bb, name);
        if (ba == bb) throw ModelError("constraint '" + name + "': both points are on the same body");
        if (!(length > 0)) throw ModelError("constraint '" + name + "': length must be positive");
        Constraint c;
        c.name = name;
        Primitive p{PrimitiveType::Distance};
        p.body_a = ba; p.a = pa; p.body_b = bb; p.b = pb; p.length = length;
        c.parts.push_back(p);
        s.constraints.push_back(c);
      }, "name"_a, "body_a"_a, "point_a"_a, "body_b"_a, "point_b"_a, "length"_a)
      .def("add_hinge", [](System& s, const std::string& name, int ba, const Vector3& pa, const Vector3& axa, int bb, const Vector3& pb, const Vector3& axb) {
        check_body_or_world(s, ba, name);
        check_body_or_world(s, bb, name);
        s.constraints.push_back(hinge_constraint(name, ba, pa, axa, bb, pb, axb));
      }, "name"_a, "body_a"_a, "point_a"_a, "axis_a"_a, "body_b"_a, "point_b"_a, "axis_b"_a)
      .def("add_weld", [](System& s, const std::string& name, int ba, int bb, const Matrix3& R, const Vector3& t) {
        check_body_or_world(s, ba, name);
        check_body_or_world(s, bb, name);
        s.constraints.push_back(weld_constraint(name, ba, bb, SE3(R, t)));
      }, "name"_a, "body_a"_a, "body_b"_a, "R_ba"_a, "t_ba"_a)
      .def("add_user_constraint", [](System& s, const std::string& name, int rows,
                                     std::function<VectorX(const VectorX&)> g, std::function<MatrixX(const VectorX&)> G) {
        if (rows <= 0) throw ModelError("constraint '" + name + "': rows must be positive");
        Constraint c;
        c.name = name;
        c.user = std::make_shared<UserConstraint>(UserConstraint{rows, std::move(g), std::move(G)});
        s.constraints.push_back(c);
      }, "name"_a, "rows"_a, "g"_a, "G"_a, "A user-defined holonomic constraint g(q) = 0 with G = dg/dq T(q) (rows x nv). Slow path.")
      .def("add_joint_spring_damper", [](System& s, const std::string& name, int body, int dof, nb::handle k, nb::handle c, nb::handle q_ref) {
        check_body_or_world(s, body, name);
        if (body < 0 || dof < 0 || dof >= s.model.joints[body].nv)
          throw ModelError("force '" + name + "': joint '" + (body >= 0 ? s.model.joints[body].name : "world") + "' has no dof " + std::to_string(dof));
        auto e = std::make_shared<JointSpringDamper>();
        e->name = name; e->body = body; e->dof = dof;
        e->stiffness = param_ref(s, k); e->damping = param_ref(s, c); e->q_ref = param_ref(s, q_ref);
        add_force(s, e);
      }, "name"_a, "body"_a, "dof"_a, "stiffness"_a, "damping"_a, "q_ref"_a = 0.0)
      .def("add_point_spring_damper", [](System& s, const std::string& name, int ba, const Vector3& pa, int bb, const Vector3& pb,
                                         nb::handle k, nb::handle c, nb::handle L0, bool tension_only, const VectorX& cx, const VectorX& cf) {
        check_body_or_world(s, ba, name);
        check_body_or_world(s, bb, name);
        if (ba == bb) throw ModelError("force '" + name + "': both points are on the same body");
        if (cx.size() != cf.size() || cx.size() == 1) throw ModelError("force '" + name + "': the curve needs matching x and f of >= 2 points");
        for (int i = 1; i < cx.size(); ++i)
          if (!(cx[i] > cx[i - 1])) throw ModelError("force '" + name + "': curve x must increase");
        auto e = std::make_shared<PointSpringDamper>();
        e->name = name; e->body_a = ba; e->a = pa; e->body_b = bb; e->b = pb;
        e->stiffness = param_ref(s, k); e->damping = param_ref(s, c); e->rest_length = param_ref(s, L0);
        e->tension_only = tension_only; e->curve_x = cx; e->curve_f = cf;
        add_force(s, e);
      }, "name"_a, "body_a"_a, "point_a"_a, "body_b"_a, "point_b"_a, "stiffness"_a, "damping"_a, "rest_length"_a,
         "tension_only"_a = false, "curve_x"_a = VectorX(), "curve_f"_a = VectorX())
      .def("add_control_line", [](System& s, const std::string& name, int ba, const Vector3& pa, int bb, const Vector3& pb,
                                  const std::string& input, nb::handle F0, nb::handle k, nb::handle gain) {
        check_body_or_world(s, ba, name);
        check_body_or_world(s, bb, name);
        auto e = std::make_shared<ControlLine>();
        e->name = name; e->body_a = ba; e->a = pa; e->body_b = bb; e->b = pb;
        e->input = s.input_index(input); e->F0 = param_ref(s, F0); e->k = param_ref(s, k); e->gain = param_ref(s, gain);
        add_force(s, e);
      }, "name"_a, "body_a"_a, "point_a"_a, "body_b"_a, "point_b"_a, "input"_a, "F0"_a, "k"_a, "gain"_a = 1.0)
      .def("add_parafoil_aerodynamics", [](System& s, const std::string& name, int canopy, const Vector3& cg, const Matrix3& axes,
                                           int capsule, nb::dict coeffs, const std::string& dl, const std::string& dr,
                                           nb::handle wind_speed, nb::handle wind_from, std::vector<std::string> gusts, bool isa,
                                           nb::handle wind_north, nb::handle wind_east) {
        check_body_or_world(s, canopy, name);
        check_body_or_world(s, capsule, name);
        auto e = std::make_shared<ParafoilAerodynamics>();
        e->name = name; e->canopy = canopy; e->canopy_cg = cg; e->canopy_axes = axes; e->capsule = capsule;
        e->delta_l = s.input_index(dl); e->delta_r = s.input_index(dr); e->isa = isa;
        const auto& keys = ParafoilAerodynamics::parameter_names();
        for (size_t k = 0; k < keys.size(); ++k) {
          if (!coeffs.contains(keys[k].c_str())) throw ModelError("force '" + name + "': no value or parameter for '" + keys[k] + "'");
          e->coef[k] = param_ref(s, coeffs[keys[k].c_str()]);
        }
        e->wind.speed = param_ref(s, wind_speed);
        e->wind.from_deg = param_ref(s, wind_from);
        e->wind.north = param_ref(s, wind_north);
        e->wind.east = param_ref(s, wind_east);
        if (!gusts.empty()) {
          if (gusts.size() != 3) throw ModelError("force '" + name + "': gusts need three input channels (u, v, w)");
          e->wind.gust_u = s.input_index(gusts[0]); e->wind.gust_v = s.input_index(gusts[1]); e->wind.gust_w = s.input_index(gusts[2]);
        }
        add_force(s, e);
      }, "name"_a, "canopy"_a, "canopy_cg"_a, "canopy_axes"_a, "capsule"_a, "coefficients"_a, "delta_l"_a, "delta_r"_a,
         "wind_speed"_a, "wind_from_deg"_a, "gust_inputs"_a = std::vector<std::string>(), "isa"_a = false,
         "wind_north"_a = 0.0, "wind_east"_a = 0.0)
      .def("add_apparent_mass", [](System& s, const std::string& name, int canopy, const Vector3& cg, const Matrix3& axes,
                                   nb::handle scale, nb::handle a_star, nb::handle t_star, nb::handle rho, nb::handle b, nb::handle c) {
        check_body_or_world(s, canopy, name);
        auto e = std::make_shared<ApparentMass>();
        e->name = name; e->canopy = canopy; e->canopy_cg = cg; e->canopy_axes = axes;
        e->scale = param_ref(s, scale); e->a_star = param_ref(s, a_star); e->t_star = param_ref(s, t_star);
        e->rho = param_ref(s, rho); e->b = param_ref(s, b); e->c = param_ref(s, c);
        add_force(s, e);
      }, "name"_a, "canopy"_a, "canopy_cg"_a, "canopy_axes"_a, "scale"_a, "a_star"_a, "t_star"_a, "rho"_a, "b"_a, "c"_a)
      .def("set_actuator", [](System& s, std::vector<std::string> channels, bool lag, bool play, nb::handle tau, nb::handle delay,
                              nb::handle friction, nb::handle k_line) {
        auto a = std::make_shared<Actuator>();
        for (const auto& c : channels) a->channels.push_back(s.input_index(c));
        a->has_lag = lag; a->has_play = play;
        a->tau = param_ref(s, tau); a->delay = param_ref(s, delay); a->friction = param_ref(s, friction); a->k_line = param_ref(s, k_line);
        s.actuator = a;
      }, "channels"_a, "lag"_a, "play"_a, "tau"_a, "delay"_a, "friction"_a, "k_line"_a,
         "The actuator stage: commands delayed, lagged (lag) and passed through the line-guide play (play).")
      .def("add_user_force", [](System& s, const std::string& name, nb::callable law) {
        auto e = std::make_shared<UserForce>();
        e->name = name;
        // The integrator runs without the GIL: take it for each call of the Python law.
        e->law = [law](double t, const VectorX& q, const VectorX& v, const VectorX& u, const VectorX& p, MatrixX& F, VectorX& tau) {
          nb::gil_scoped_acquire gil;
          nb::object r = law(t, q, v, u, p);
          auto pair = nb::cast<std::pair<MatrixX, VectorX>>(r);
          F = pair.first;
          tau = pair.second;
        };
        add_force(s, e);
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
      .def_rw("max_steps", &SimulationOptions::max_steps)
      .def_rw("max_wall_s", &SimulationOptions::max_wall_s)
      .def_rw("newton_coefficient", &SimulationOptions::newton_coefficient);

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
  m.def("locked_configuration", &locked_configuration, "full"_a, "locked"_a, "q"_a);
}
