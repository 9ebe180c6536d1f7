#include "alexcore/model.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>

namespace alexcore {

namespace {
struct JointDims {
  int nq, nv;
};
// The axis scaled to unit length; one already unit to rounding is kept as it
// is, so that a serialized model reads back bit for bit.
Vector3 unit(const Vector3& axis) {
  const double n = axis.norm();
  return std::abs(n - 1.0) <= 4 * std::numeric_limits<double>::epsilon() ? axis : Vector3(axis / n);
}

JointDims dims(JointType type) {
  switch (type) {
    case JointType::Fixed: return {0, 0};
    case JointType::Revolute:
    case JointType::Prismatic: return {1, 1};
    case JointType::Universal: return {2, 2};
    case JointType::Spherical: return {4, 3};
    case JointType::FreeFlyer: return {7, 6};
  }
  return {0, 0};
}
}  // namespace

const char* joint_type_name(JointType type) {
  switch (type) {
    case JointType::Fixed: return "fixed";
    case JointType::Revolute: return "revolute";
    case JointType::Prismatic: return "prismatic";
    case JointType::Universal: return "universal";
    case JointType::Spherical: return "spherical";
    case JointType::FreeFlyer: return "free";
  }
  return "?";
}

JointType joint_type_from_name(const std::string& name) {
  for (JointType t : {JointType::Fixed, JointType::Revolute, JointType::Prismatic,
                      JointType::Universal, JointType::Spherical, JointType::FreeFlyer})
    if (name == joint_type_name(t)) return t;
  if (name == "hinge") return JointType::Revolute;
  if (name == "ball") return JointType::Spherical;
  if (name == "slide") return JointType::Prismatic;
  if (name == "freeflyer" || name == "free_flyer") return JointType::FreeFlyer;
  throw ModelError("unknown joint type '" + name +
                   "' (fixed, revolute/hinge, prismatic/slide, universal, spherical/ball, free)");
}

int Model::body_index(const std::string& name) const {
  for (int i = 0; i < nbodies(); ++i)
    if (bodies[i].name == name) return i;
  throw ModelError("no body named '" + name + "' in the model");
}

double Model::total_mass() const {
  double m = 0.0;
  for (const Body& b : bodies) m += b.inertia.mass;
  return m;
}

void check_inertia(const Inertia& I, const std::string& who) {
  std::ostringstream msg;
  if (!std::isfinite(I.mass) || I.mass <= 0.0) {
    msg << who << ": mass must be positive and finite, got " << I.mass;
    throw ModelError(msg.str());
  }
  if (!I.com.allFinite() || !I.I_com.allFinite()) throw ModelError(who + ": inertia or centre of mass is not finite");
  const double scale = std::max(1.0, I.I_com.cwiseAbs().maxCoeff());
  if ((I.I_com - I.I_com.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
    throw ModelError(who + ": inertia matrix is not symmetric");
  Eigen::SelfAdjointEigenSolver<Matrix3> eig(I.I_com);
  const Vector3 l = eig.eigenvalues();
  if (l.minCoeff() <= 0.0) {
    msg << who << ": inertia matrix is not positive definite (principal moments " << l.transpose() << ")";
    throw ModelError(msg.str());
  }
  const double tol = 1e-9 * l.sum();
  if (l[0] + l[1] < l[2] - tol || l[0] + l[2] < l[1] - tol || l[1] + l[2] < l[0] - tol) {
    msg << who << ": principal moments " << l.transpose() << " break the triangle inequality";
    throw ModelError(msg.str());
  }
}

int ModelBuilder::add_body(const std::string& name, const std::string& parent, JointType type,
                           const SE3& placement, const Inertia& inertia, const Vector3& axis,
                           const Vector3& axis2) {
  if (name.empty() || name == "world") throw ModelError("a body needs a name other than '' or 'world'");
  for (const Body& b : model_.bodies)
    if (b.name == name) throw ModelError("body '" + name + "' is defined twice");
  int parent_index = -1;
  if (!parent.empty() && parent != "world") {
    parent_index = -2;
    for (int i = 0; i < model_.nbodies(); ++i)
      if (model_.bodies[i].name == parent) parent_index = i;
    if (parent_index == -2)
      throw ModelError("body '" + name + "': unknown parent '" + parent +
                       "' (parents must be defined before their children; a cycle cannot be)");
  }
  check_inertia(inertia, "body '" + name + "'");
  if (!placement.R.allFinite() || !placement.t.allFinite() ||
      (placement.R.transpose() * placement.R - Matrix3::Identity()).cwiseAbs().maxCoeff() > 1e-9)
    throw ModelError("body '" + name + "': joint placement is not a finite rotation and translation");
  // A free joint's pose is all in q; a placement would only make q differ
  // from the world pose that MuJoCo and Pinocchio store for it.
  if (type == JointType::FreeFlyer &&
      (parent_index != -1 || (placement.R - Matrix3::Identity()).norm() > 1e-12 || placement.t.norm() > 1e-12))
    throw ModelError("body '" + name + "': a free joint must attach to the world with an identity placement");
  Joint j;
  j.name = name;
  j.type = type;
  j.parent = parent_index;
  j.placement = placement;
  const bool needs_axis = type == JointType::Revolute || type == JointType::Prismatic ||
                          type == JointType::Universal;
  if (needs_axis) {
    if (!axis.allFinite() || axis.norm() < 1e-12)
      throw ModelError("body '" + name + "': joint axis is zero or not finite");
    j.axis = unit(axis);
  }
  if (type == JointType::Universal) {
    if (!axis2.allFinite() || axis2.norm() < 1e-12)
      throw ModelError("body '" + name + "': second joint axis is zero or not finite");
    j.axis2 = unit(axis2);
    if (std::abs(j.axis.dot(j.axis2)) > 1e-9)
      throw ModelError("body '" + name + "': universal joint axes must be orthogonal");
  }
  const JointDims d = dims(type);
  j.idx_q = model_.nq;
  j.nq = d.nq;
  j.idx_v = model_.nv;
  j.nv = d.nv;
  model_.nq += d.nq;
  model_.nv += d.nv;
  model_.joints.push_back(j);
  model_.bodies.push_back(Body{name, inertia});
  return model_.nbodies() - 1;
}

// Bodies are stored depth-first, children in the order they were added, as
// MuJoCo and Pinocchio store them: then q and v have the same layout in all three.
Model ModelBuilder::build() const {
  if (model_.bodies.empty()) throw ModelError("the model has no bodies");
  const int n = model_.nbodies();
  std::vector<int> order, stack;
  for (int i = n - 1; i >= 0; --i)
    if (model_.joints[i].parent < 0) stack.push_back(i);
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    order.push_back(i);
    for (int c = n - 1; c >= 0; --c)
      if (model_.joints[c].parent == i) stack.push_back(c);
  }
  std::vector<int> new_index(n);
  for (int k = 0; k < n; ++k) new_index[order[k]] = k;
  Model out;
  out.gravity = model_.gravity;
  for (int k = 0; k < n; ++k) {
    Joint j = model_.joints[order[k]];
    if (j.parent >= 0) j.parent = new_index[j.parent];
    j.idx_q = out.nq;
    j.idx_v = out.nv;
    out.nq += j.nq;
    out.nv += j.nv;
    out.joints.push_back(j);
    out.bodies.push_back(model_.bodies[order[k]]);
  }
  return out;
}

Data::Data(const Model& model)
    : liMi(model.nbodies()),
      oMi(model.nbodies()),
      S(model.nbodies()),
      J(Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nv)),
      v(model.nbodies(), Motion::Zero()),
      a(model.nbodies(), Motion::Zero()),
      cJ(model.nbodies(), Motion::Zero()),
      f(model.nbodies(), Force::Zero()),
      Yc(model.nbodies(), Matrix6::Zero()),
      pA(model.nbodies(), Force::Zero()),
      U(model.nbodies()),
      Dinv(model.nbodies()),
      u(model.nbodies()),
      a_gf(model.nbodies(), Motion::Zero()),
      tau(VectorX::Zero(model.nv)),
      zero_v(VectorX::Zero(model.nv)),
      M(MatrixX::Zero(model.nv, model.nv)),
      ddq(VectorX::Zero(model.nv)),
      nv_subtree(model.nbodies(), 0),
      ov(model.nbodies(), Motion::Zero()),
      oa_gf(model.nbodies(), Motion::Zero()),
      oh(model.nbodies(), Force::Zero()),
      of(model.nbodies(), Force::Zero()),
      oYcrb(model.nbodies(), Matrix6::Zero()),
      doYcrb(model.nbodies(), Matrix6::Zero()),
      dtau_dq(MatrixX::Zero(model.nv, model.nv)),
      dtau_dv(MatrixX::Zero(model.nv, model.nv)),
      Minv(MatrixX::Zero(model.nv, model.nv)),
      ddq_dq(MatrixX::Zero(model.nv, model.nv)),
      ddq_dv(MatrixX::Zero(model.nv, model.nv)),
      M_llt(model.nv) {
  for (int i = 0; i < model.nbodies(); ++i) {
    const int nv = model.joints[i].nv;
    S[i] = Matrix6x::Zero(6, nv);
    U[i] = Matrix6x::Zero(6, nv);
    Dinv[i].setZero(nv, nv);
    u[i].setZero(nv);
  }
  for (int i = model.nbodies() - 1; i >= 0; --i) {
    nv_subtree[i] += model.joints[i].nv;
    if (model.joints[i].parent >= 0) nv_subtree[model.joints[i].parent] += nv_subtree[i];
  }
  for (auto* m : {&dJ, &dVdq, &dAdq, &dAdv, &dFdq, &dFdv, &dFda, &dYtJ}) m->setZero(6, model.nv);
}

}  // namespace alexcore
