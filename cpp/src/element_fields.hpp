// The fields of each element kind, in the order of the system text, each
// bound to the member it sets: the one place a kind's fields are written
// down. The builder (system_builder.cpp), the system text
// (system_serialization.cpp) and element_kinds() are visitors of it. A
// visitor f has
//   f.line(key)                      the system-text line the fields after it are on
//   f(type, name, member, need)      one field
#pragma once

#include "alexcore/aerodynamics.hpp"
#include "alexcore/system_builder.hpp"

namespace alexcore::element_fields {

enum class Need { Required, Optional, ParameterOfItsName };

// The loop closures as given; the builder turns them into primitives.
struct Coincident {
  int body_a = -1, body_b = -1;
  Vector3 point_a = Vector3::Zero(), point_b = Vector3::Zero();
};
struct Distance : Coincident {
  double length = 0.0;
};
struct Hinge : Coincident {
  Vector3 axis_a = Vector3::Zero(), axis_b = Vector3::Zero();
};
struct Weld {
  int body_a = -1, body_b = -1;
  Matrix3 R_ba = Matrix3::Identity();  // body a's frame in body b's
  Vector3 t_ba = Vector3::Zero();
};

template <class F>
void point(F& f, const char* body, int& b, const char* name, Vector3& p) {
  f(FieldType::BodyOrWorld, body, b, Need::Required);
  f(FieldType::Vector, name, p, Need::Required);
}
template <class F>
void two_points(F& f, int& body_a, Vector3& a, int& body_b, Vector3& b) {
  point(f, "body_a", body_a, "point_a", a);
  point(f, "body_b", body_b, "point_b", b);
}

template <class F>
void fields(Coincident& e, F& f) {
  two_points(f, e.body_a, e.point_a, e.body_b, e.point_b);
}
template <class F>
void fields(Distance& e, F& f) {
  two_points(f, e.body_a, e.point_a, e.body_b, e.point_b);
  f(FieldType::Number, "length", e.length, Need::Required);
}
template <class F>
void fields(Hinge& e, F& f) {
  point(f, "body_a", e.body_a, "point_a", e.point_a);
  f(FieldType::Vector, "axis_a", e.axis_a, Need::Required);
  point(f, "body_b", e.body_b, "point_b", e.point_b);
  f(FieldType::Vector, "axis_b", e.axis_b, Need::Required);
}
template <class F>
void fields(Weld& e, F& f) {
  f(FieldType::BodyOrWorld, "body_a", e.body_a, Need::Required);
  f(FieldType::BodyOrWorld, "body_b", e.body_b, Need::Required);
  f(FieldType::Rotation, "R_ba", e.R_ba, Need::Required);
  f(FieldType::Vector, "t_ba", e.t_ba, Need::Required);
}
template <class F>
void fields(JointSpringDamper& e, F& f) {
  f.line("joint");
  f(FieldType::Body, "body", e.body, Need::Required);
  f(FieldType::Dof, "dof", e.dof, Need::Required);
  f.line("law");
  f(FieldType::Param, "stiffness", e.stiffness, Need::Optional);
  f(FieldType::Param, "damping", e.damping, Need::Optional);
  f(FieldType::Param, "q_ref", e.q_ref, Need::Optional);
}
template <class F>
void fields(PointSpringDamper& e, F& f) {
  f.line("points");
  two_points(f, e.body_a, e.a, e.body_b, e.b);
  f.line("law");
  f(FieldType::Param, "stiffness", e.stiffness, Need::Optional);
  f(FieldType::Param, "damping", e.damping, Need::Optional);
  f(FieldType::Param, "rest_length", e.rest_length, Need::Optional);
  f(FieldType::Flag, "tension_only", e.tension_only, Need::Optional);
  f.line("curve");
  f(FieldType::Numbers, "curve_x", e.curve_x, Need::Optional);
  f(FieldType::Numbers, "curve_f", e.curve_f, Need::Optional);
}
template <class F>
void fields(ControlLine& e, F& f) {
  f.line("points");
  two_points(f, e.body_a, e.a, e.body_b, e.b);
  f.line("law");
  f(FieldType::Input, "input", e.input, Need::Required);
  f(FieldType::Param, "F0", e.F0, Need::Optional);
  f(FieldType::Param, "k", e.k, Need::Optional);
  f(FieldType::Param, "gain", e.gain, Need::Optional);
}
template <class F>
void fields(ParafoilAerodynamics& e, F& f) {
  f.line("bodies");
  f(FieldType::Body, "canopy", e.canopy, Need::Required);
  f(FieldType::Body, "capsule", e.capsule, Need::Required);
  f(FieldType::Vector, "canopy_cg", e.canopy_cg, Need::Required);
  f(FieldType::Rotation, "canopy_axes", e.canopy_axes, Need::Optional);
  f.line("inputs");
  f(FieldType::Input, "delta_l", e.delta_l, Need::Required);
  f(FieldType::Input, "delta_r", e.delta_r, Need::Required);
  f(FieldType::Flag, "isa", e.isa, Need::Optional);
  f.line("wind");
  f(FieldType::Param, "wind_speed", e.wind.speed, Need::Optional);
  f(FieldType::Param, "wind_from_deg", e.wind.from_deg, Need::Optional);
  f(FieldType::Param, "wind_north", e.wind.north, Need::Optional);
  f(FieldType::Param, "wind_east", e.wind.east, Need::Optional);
  f(FieldType::Gusts, "gusts", e.wind.gusts, Need::Optional);
  f.line("coefficients");
  const auto& names = ParafoilAerodynamics::parameter_names();
  for (size_t k = 0; k < names.size(); ++k) f(FieldType::Param, names[k], e.coef[k], Need::ParameterOfItsName);
}
template <class F>
void fields(ApparentMass& e, F& f) {
  f.line("bodies");
  f(FieldType::Body, "canopy", e.canopy, Need::Required);
  f(FieldType::Vector, "canopy_cg", e.canopy_cg, Need::Required);
  f(FieldType::Rotation, "canopy_axes", e.canopy_axes, Need::Optional);
  f(FieldType::Number, "tau", e.tau, Need::Optional);
  f.line("law");
  f(FieldType::Param, "scale", e.scale, Need::ParameterOfItsName);
  f(FieldType::Param, "a_star", e.a_star, Need::ParameterOfItsName);
  f(FieldType::Param, "t_star", e.t_star, Need::ParameterOfItsName);
  f(FieldType::Param, "rho", e.rho, Need::ParameterOfItsName);
  f(FieldType::Param, "b", e.b, Need::ParameterOfItsName);
  f(FieldType::Param, "c", e.c, Need::ParameterOfItsName);
}

// Calls fn(kind, an element of that kind with its defaults) for every kind.
template <class Fn>
void for_each_kind(Fn&& fn) {
  fn("coincident", Coincident{});
  fn("distance", Distance{});
  fn("hinge", Hinge{});
  fn("weld", Weld{});
  fn("joint_spring_damper", JointSpringDamper{});
  fn("point_spring_damper", PointSpringDamper{});
  fn("control_line", ControlLine{});
  fn("parafoil_aero", ParafoilAerodynamics{});
  fn("apparent_mass", ApparentMass{});
}

// The checks across fields, once each field passed its own; fail(field, what) throws.
template <class E, class Fail>
void check(const E&, const Model&, const Fail&) {}
template <class Fail>
void distinct_bodies(int body_a, int body_b, const Fail& fail) {
  if (body_a == body_b) fail("body_b", "both points are on the same body");
}
template <class Fail>
void check(const Coincident& e, const Model&, const Fail& fail) {
  distinct_bodies(e.body_a, e.body_b, fail);
}
template <class Fail>
void check(const Distance& e, const Model& model, const Fail& fail) {
  check(static_cast<const Coincident&>(e), model, fail);
  if (!(e.length > 0)) fail("length", "must be positive");
}
template <class Fail>
void check(const JointSpringDamper& e, const Model& model, const Fail& fail) {
  if (e.dof >= model.joints[e.body].nv)
    fail("dof", "joint '" + model.joints[e.body].name + "' has no dof " + std::to_string(e.dof));
}
template <class Fail>
void check(const PointSpringDamper& e, const Model&, const Fail& fail) {
  distinct_bodies(e.body_a, e.body_b, fail);
  if (e.curve_x.size() != e.curve_f.size() || e.curve_x.size() == 1)
    fail("curve_x", "the curve needs matching x and f of >= 2 points");
  for (int i = 1; i < e.curve_x.size(); ++i)
    if (!(e.curve_x[i] > e.curve_x[i - 1])) fail("curve_x", "must increase");
}

}  // namespace alexcore::element_fields
