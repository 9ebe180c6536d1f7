#include "alexcore/system.hpp"

namespace alexcore {

namespace {
// Two unit vectors orthogonal to n and to each other.
void orthogonal_pair(const Vector3& n, Vector3& e1, Vector3& e2) {
  const Vector3 t = std::abs(n.x()) < 0.9 ? Vector3::UnitX() : Vector3::UnitY();
  e1 = n.cross(t).normalized();
  e2 = n.cross(e1).normalized();
}
Primitive perpendicular(int body_a, const Vector3& a, int body_b, const Vector3& b) {
  Primitive p{PrimitiveType::Perpendicular};
  p.body_a = body_a;
  p.body_b = body_b;
  p.a = a;
  p.b = b;
  return p;
}
}  // namespace

Constraint hinge_constraint(const std::string& name, int body_a, const Vector3& pa, const Vector3& axis_a,
                            int body_b, const Vector3& pb, const Vector3& axis_b) {
  if (body_a == body_b) throw ModelError("constraint '" + name + "': both points are on the same body");
  if (axis_a.norm() < 1e-12 || axis_b.norm() < 1e-12) throw ModelError("constraint '" + name + "': zero axis");
  Constraint c;
  c.name = name;
  Primitive point{PrimitiveType::Coincident};
  point.body_a = body_a;
  point.body_b = body_b;
  point.a = pa;
  point.b = pb;
  c.parts.push_back(point);
  Vector3 e1, e2;
  orthogonal_pair(axis_a.normalized(), e1, e2);
  c.parts.push_back(perpendicular(body_a, e1, body_b, axis_b.normalized()));
  c.parts.push_back(perpendicular(body_a, e2, body_b, axis_b.normalized()));
  return c;
}

Constraint weld_constraint(const std::string& name, int body_a, int body_b, const SE3& X_ba) {
  if (body_a == body_b) throw ModelError("constraint '" + name + "': a body cannot be welded to itself");
  Constraint c;
  c.name = name;
  Primitive point{PrimitiveType::Coincident};
  point.body_a = body_a;
  point.body_b = body_b;
  point.a = Vector3::Zero();
  point.b = X_ba.t;  // body a's origin, in body b's frame
  c.parts.push_back(point);
  // Body a's axis i stays orthogonal to body b's image of axis j, for the pairs (2,3), (3,1), (1,2).
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    c.parts.push_back(perpendicular(body_a, Vector3::Unit(i), body_b, X_ba.R * Vector3::Unit(j)));
  }
  return c;
}

}  // namespace alexcore
