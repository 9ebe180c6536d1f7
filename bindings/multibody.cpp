#include <nanobind/eigen/dense.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/vector.h>

#include "alexcore/algorithms.hpp"
#include "bindings.hpp"
#include "numpy_result.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace alexcore;

namespace {
ReferenceFrame frame_from_name(const std::string& name) {
  if (name == "local") return ReferenceFrame::Local;
  if (name == "world") return ReferenceFrame::World;
  if (name == "local_world_aligned") return ReferenceFrame::LocalWorldAligned;
  throw ModelError("unknown reference frame '" + name + "' (local, world, local_world_aligned)");
}
// External forces from Python: an (nbodies x 6) array, one row per body, body frame.
std::vector<Force> forces_from_rows(const Model& model, const MatrixX& rows) {
  if (rows.rows() != model.nbodies() || rows.cols() != 6)
    throw ModelError("fext must be an (nbodies x 6) array of [force, torque] rows, body frames");
  std::vector<Force> f(model.nbodies());
  for (int i = 0; i < model.nbodies(); ++i) f[i] = rows.row(i).transpose();
  return f;
}
// fext from Python, None or rows as above, alive for the call.
struct OptionalForces {
  std::vector<Force> rows;
  bool given = false;
  const std::vector<Force>* get() const { return given ? &rows : nullptr; }
};
OptionalForces optional_forces(const Model& model, const nb::object& fext) {
  if (fext.is_none()) return {};
  return {forces_from_rows(model, nb::cast<MatrixX>(fext)), true};
}
// The arguments of the dynamics functions: data, q, v and an acceleration or torque named `what`.
void check_state(const Model& mo, const Data& d, const VectorX& q, const VectorX& v, const VectorX& x,
                 const char* what) {
  check_data(mo, d);
  check_configuration(mo, q);
  check_velocity(mo, v);
  check_velocity(mo, x, what);
}
void check_body(int nbodies, int body) {
  if (body < 0 || body >= nbodies)
    throw ModelError("body index " + std::to_string(body) + " out of range (the model has " +
                     std::to_string(nbodies) + " bodies)");
}
void check_body(const Model& model, int body) { check_body(model.nbodies(), body); }
void check_body(const Data& data, int body) { check_body(static_cast<int>(data.oMi.size()), body); }
}  // namespace

void bind_multibody(nb::module_& m) {
  nb::class_<Model>(m, "Model", "Immutable description of a kinematic tree (build it with ModelBuilder).")
      .def_ro("nq", &Model::nq)
      .def_ro("nv", &Model::nv)
      .def_prop_ro("nbodies", &Model::nbodies)
      .def_ro("gravity", &Model::gravity)
      .def_prop_ro("total_mass", &Model::total_mass)
      .def("body_index", &Model::body_index, "name"_a)
      .def_prop_ro("body_names", [](const Model& mo) {
        std::vector<std::string> n;
        for (const Body& b : mo.bodies) n.push_back(b.name);
        return n;
      })
      .def("body", [](const Model& mo, int i) {
        check_body(mo, i);
        const Body& b = mo.bodies[i];
        const Joint& j = mo.joints[i];
        nb::dict d;
        d["name"] = b.name;
        d["parent"] = j.parent;
        d["joint"] = std::string(joint_type_name(j.type));
        d["placement_R"] = j.placement.R;
        d["placement_t"] = j.placement.t;
        d["axis"] = j.axis;
        d["axis2"] = j.axis2;
        d["mass"] = b.inertia.mass;
        d["com"] = b.inertia.com;
        d["inertia"] = b.inertia.I_com;
        d["idx_q"] = j.idx_q;
        d["nq"] = j.nq;
        d["idx_v"] = j.idx_v;
        d["nv"] = j.nv;
        return d;
      }, "index"_a, "The body's joint and inertia as a dict.");

  nb::class_<ModelBuilder>(m, "ModelBuilder")
      .def(nb::init<>())
      .def("add_body",
           [](ModelBuilder& b, const std::string& name, const std::string& parent,
              const std::string& joint, const Matrix3& R, const Vector3& t, double mass,
              const Vector3& com, const Matrix3& inertia, const Vector3& axis, const Vector3& axis2) {
             Inertia I;
             I.mass = mass;
             I.com = com;
             I.I_com = inertia;
             return b.add_body(name, parent, joint_type_from_name(joint), SE3(R, t), I, axis, axis2);
           },
           "name"_a, "parent"_a, "joint"_a, "placement_R"_a, "placement_t"_a, "mass"_a, "com"_a,
           "inertia"_a, "axis"_a = Vector3::UnitX(), "axis2"_a = Vector3::UnitY())
      .def("set_gravity", &ModelBuilder::set_gravity)
      .def("build", &ModelBuilder::build);

  nb::class_<Data>(m, "Data", "Workspace of the algorithms for one Model.")
      .def(nb::init<const Model&>(), "model"_a)
      .def("__init__", [](Data*, nb::handle model) {  // tried after the Model overload fails
        throw ModelError(std::string("model must be an alexcore.Model, got ") + nb::repr(model).c_str());
      }, "model"_a.none())
      .def_prop_ro("oMi", [](const Data& d) {
        std::vector<std::pair<Matrix3, Vector3>> out;
        for (const SE3& X : d.oMi) out.emplace_back(X.R, X.t);
        return out;
      })
      .def_prop_ro("v", [](const Data& d) { return d.v; })
      .def_prop_ro("a", [](const Data& d) { return d.a; });

  m.def("neutral", [](const Model& mo) { return bindings::numpy_vector(neutral(mo)); }, "model"_a);
  m.def("integrate", [](const Model& mo, const VectorX& q, const VectorX& v) {
    check_configuration(mo, q);
    check_velocity(mo, v);
    return bindings::numpy_vector(integrate(mo, q, v));
  }, "model"_a, "q"_a, "v"_a);
  m.def("difference", [](const Model& mo, const VectorX& q0, const VectorX& q1) {
    check_configuration(mo, q0);
    check_configuration(mo, q1);
    return bindings::numpy_vector(difference(mo, q0, q1));
  }, "model"_a, "q0"_a, "q1"_a);
  m.def("normalize", [](const Model& mo, const VectorX& q) {
    if (q.size() != mo.nq) throw ModelError("q has the wrong size");
    return bindings::numpy_vector(normalize(mo, q));
  }, "model"_a, "q"_a);
  m.def("tangent_map", [](const Model& mo, const VectorX& q) {
    check_configuration(mo, q);
    return bindings::numpy_matrix(tangent_map(mo, q));
  }, "model"_a, "q"_a);

  m.def("forward_kinematics", [](const Model& mo, Data& d, const VectorX& q, nb::object v, nb::object a) {
    check_data(mo, d);
    check_configuration(mo, q);
    if (v.is_none()) return forward_kinematics(mo, d, q);
    const VectorX vv = nb::cast<VectorX>(v);
    check_velocity(mo, vv);
    if (a.is_none()) return forward_kinematics(mo, d, q, vv);
    const VectorX aa = nb::cast<VectorX>(a);
    check_velocity(mo, aa, "a");
    forward_kinematics(mo, d, q, vv, aa);
  }, "model"_a, "data"_a, "q"_a, "v"_a = nb::none(), "a"_a = nb::none());
  m.def("point_position", [](const Data& d, int body, const Vector3& p) {
    check_body(d, body);
    return bindings::numpy_vector(point_position(d, body, p));
  },
        "data"_a, "body"_a, "point"_a);
  m.def("point_velocity", [](const Data& d, int body, const Vector3& p) {
    check_body(d, body);
    return bindings::numpy_vector(point_velocity(d, body, p));
  },
        "data"_a, "body"_a, "point"_a);
  m.def("point_acceleration", [](const Data& d, int body, const Vector3& p) {
    check_body(d, body);
    return bindings::numpy_vector(point_acceleration(d, body, p));
  },
        "data"_a, "body"_a, "point"_a);
  m.def("body_jacobian", [](const Model& mo, const Data& d, int body, const std::string& frame) {
    check_body(mo, body);
    check_data(mo, d);
    MatrixX J;
    body_jacobian(mo, d, body, frame_from_name(frame), J);
    return bindings::numpy_matrix(J);
  }, "model"_a, "data"_a, "body"_a, "frame"_a = "local");
  m.def("point_jacobian", [](const Model& mo, const Data& d, int body, const Vector3& p) {
    check_body(mo, body);
    check_data(mo, d);
    MatrixX J;
    point_jacobian(mo, d, body, p, J);
    return bindings::numpy_matrix(J);
  }, "model"_a, "data"_a, "body"_a, "point"_a);

  m.def("rnea", [](const Model& mo, Data& d, const VectorX& q, const VectorX& v, const VectorX& a, nb::object fext) {
    check_state(mo, d, q, v, a, "a");
    return bindings::numpy_vector(rnea(mo, d, q, v, a, optional_forces(mo, fext).get()));
  }, "model"_a, "data"_a, "q"_a, "v"_a, "a"_a, "fext"_a = nb::none(),
     "Inverse dynamics: tau = M(q) a + h(q, v) - sum_i J_i^T fext_i.");
  m.def("nonlinear_effects", [](const Model& mo, Data& d, const VectorX& q, const VectorX& v) {
    check_data(mo, d);
    check_configuration(mo, q);
    check_velocity(mo, v);
    return bindings::numpy_vector(nonlinear_effects(mo, d, q, v));
  }, "model"_a, "data"_a, "q"_a, "v"_a);
  m.def("crba", [](const Model& mo, Data& d, const VectorX& q) {
    check_data(mo, d);
    check_configuration(mo, q);
    return bindings::numpy_matrix(crba(mo, d, q));
  }, "model"_a, "data"_a, "q"_a, "Joint-space mass matrix M(q) (symmetric, both triangles).");
  m.def("aba", [](const Model& mo, Data& d, const VectorX& q, const VectorX& v, const VectorX& tau, nb::object fext) {
    check_state(mo, d, q, v, tau, "tau");
    return bindings::numpy_vector(aba(mo, d, q, v, tau, optional_forces(mo, fext).get()));
  }, "model"_a, "data"_a, "q"_a, "v"_a, "tau"_a, "fext"_a = nb::none(), "Forward dynamics (articulated-body algorithm).");
  m.def("rnea_derivatives", [](const Model& mo, Data& d, const VectorX& q, const VectorX& v, const VectorX& a,
                               nb::object fext) {
    check_state(mo, d, q, v, a, "a");
    rnea_derivatives(mo, d, q, v, a, optional_forces(mo, fext).get());
    return nb::make_tuple(bindings::numpy_matrix(d.dtau_dq), bindings::numpy_matrix(d.dtau_dv),
                          bindings::numpy_matrix(d.M));
  }, "model"_a, "data"_a, "q"_a, "v"_a, "a"_a, "fext"_a = nb::none(),
     "(dtau_dq, dtau_dv, dtau_da) of rnea, fext fixed in the body frames; dq in the tangent space "
     "(integrate(q, dq)), as pinocchio.computeRNEADerivatives. dtau_da = M, both triangles.");
  m.def("aba_derivatives", [](const Model& mo, Data& d, const VectorX& q, const VectorX& v, const VectorX& tau,
                              nb::object fext) {
    check_state(mo, d, q, v, tau, "tau");
    aba_derivatives(mo, d, q, v, tau, optional_forces(mo, fext).get());
    return nb::make_tuple(bindings::numpy_matrix(d.ddq_dq), bindings::numpy_matrix(d.ddq_dv),
                          bindings::numpy_matrix(d.Minv));
  }, "model"_a, "data"_a, "q"_a, "v"_a, "tau"_a, "fext"_a = nb::none(),
     "(ddq_dq, ddq_dv, ddq_dtau) of aba, as pinocchio.computeABADerivatives; ddq_dtau = M^-1.");
  m.def("kinetic_energy", [](const Model& mo, Data& d, const VectorX& q, const VectorX& v) {
    check_data(mo, d);
    check_configuration(mo, q);
    check_velocity(mo, v);
    return kinetic_energy(mo, d, q, v);
  }, "model"_a, "data"_a, "q"_a, "v"_a);
  m.def("potential_energy", [](const Model& mo, Data& d, const VectorX& q) {
    check_data(mo, d);
    check_configuration(mo, q);
    return potential_energy(mo, d, q);
  }, "model"_a, "data"_a, "q"_a);
  m.def("momentum", [](const Model& mo, Data& d, const VectorX& q, const VectorX& v) {
    check_data(mo, d);
    check_configuration(mo, q);
    check_velocity(mo, v);
    return bindings::numpy_vector(momentum(mo, d, q, v));
  }, "model"_a, "data"_a, "q"_a, "v"_a, "World-frame [linear; angular] momentum about the origin.");
}
