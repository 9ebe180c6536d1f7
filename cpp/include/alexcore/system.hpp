// A constrained multibody system: a kinematic tree (Model) closed by loop
// constraints, loaded by force elements, driven by input channels, with
// named parameters. Like Model, a System is an immutable description; the
// parameter values are passed to the algorithms separately so that a fit can
// vary them without touching the description.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "alexcore/model.hpp"

namespace alexcore {

// Named parameters with their default values.
struct Parameters {
  std::vector<std::string> names;
  VectorX values;
  int index(const std::string& name) const;  // throws ModelError naming it
  int add(const std::string& name, double value);  // returns the index (existing name: overwrites)
};

// A number in an element: a parameter (index >= 0) or a constant.
struct ParamRef {
  int index = -1;
  double value = 0.0;
  double operator()(const VectorX& p) const { return index >= 0 ? p[index] : value; }
};

// Input channels (e.g. actuator strokes) as a table, linearly interpolated,
// held constant outside its time span.
struct InputTable {
  std::vector<std::string> names;
  VectorX t;  // strictly increasing
  MatrixX u;  // t.size() x names.size()
  void check() const;
  void eval(double time, VectorX& out) const;
  // Interior sample times where some channel's slope changes, ascending:
  // the integrator stops on each rather than stepping across it.
  std::vector<double> kinks() const;
};

// Holonomic loop-closure constraints are built from primitives; body -1 is
// the world. Points and vectors are fixed in their body's frame.
enum class PrimitiveType {
  Coincident,     // 3 rows: p_a - p_b = 0
  Distance,       // 1 row: (|p_a - p_b|^2 - L^2) / 2 = 0
  Perpendicular,  // 1 row: (R_a a) . (R_b b) = 0, a and b directions
};

struct Primitive {
  PrimitiveType type;
  int body_a = -1, body_b = -1;
  Vector3 a = Vector3::Zero(), b = Vector3::Zero();
  double length = 0.0;
  int rows() const { return type == PrimitiveType::Coincident ? 3 : 1; }
};

// A user-defined holonomic constraint g(q) = 0 with its velocity Jacobian
// G = dg/dq * T(q) (nrows x nv). Slow path (may call Python).
struct UserConstraint {
  int rows = 0;
  std::function<VectorX(const VectorX& q)> g;
  std::function<MatrixX(const VectorX& q)> G;
};

struct Constraint {
  std::string name;
  std::vector<Primitive> parts;
  std::shared_ptr<UserConstraint> user;  // set for a user-defined constraint
  int rows() const;
};

// What a force element sees: state, inputs and the kinematics of (q, v).
struct ForceContext {
  double t;
  const VectorX& q;
  const VectorX& v;
  const VectorX& u;        // input channels at t, after the actuator stage
  const VectorX& p;        // parameter values
  const Data& data;        // forward kinematics of (q, v) done
  const double* z = nullptr;  // the element's auxiliary states (n_aux of them)
};

// A force element adds spatial forces on bodies (body frames, at the body
// origin) and generalised joint forces. It may carry auxiliary states z
// (filters), whose rates z' = phi(...) it supplies once the accelerations
// are known; at rest they are zero.
class ForceElement {
 public:
  virtual ~ForceElement() = default;
  std::string name;
  virtual void apply(const Model& model, const ForceContext& ctx, std::vector<Force>& fext,
                     VectorX& tau) const = 0;
  virtual int n_aux() const { return 0; }
  // z' = phi(t, q, v, v', z); ctx.data holds the kinematics of (q, v, v').
  virtual void aux_rate(const Model&, const ForceContext&, double* /*zdot*/) const {}
  // Stored potential energy of conservative parts (springs), for energy checks.
  virtual double potential(const Model&, const ForceContext&) const { return 0.0; }
  // Copy of the element with its bodies and joints mapped to another model
  // (the rigid switch keeps body indices, so the default copy serves).
  virtual std::shared_ptr<ForceElement> clone() const = 0;
};

// Spring-damper on one joint degree of freedom: tau = -k (q - q_ref) - c v.
class JointSpringDamper : public ForceElement {
 public:
  int body = 0, dof = 0;  // joint of `body`, its dof-th velocity coordinate
  ParamRef stiffness, damping, q_ref;
  void apply(const Model&, const ForceContext&, std::vector<Force>&, VectorX&) const override;
  double potential(const Model&, const ForceContext&) const override;
  std::shared_ptr<ForceElement> clone() const override { return std::make_shared<JointSpringDamper>(*this); }
};

// Point-to-point spring-damper between body-fixed points (body -1 = world):
// tension T = k (L - L0) + c dL/dt, or a piecewise-linear curve T(L - L0);
// tension_only: lines cannot push (T >= 0).
class PointSpringDamper : public ForceElement {
 public:
  int body_a = -1, body_b = -1;
  Vector3 a = Vector3::Zero(), b = Vector3::Zero();
  ParamRef stiffness, damping, rest_length;
  bool tension_only = false;
  VectorX curve_x, curve_f;  // optional T(stretch) table replacing k (stretch)
  void apply(const Model&, const ForceContext&, std::vector<Force>&, VectorX&) const override;
  double potential(const Model&, const ForceContext&) const override;
  std::shared_ptr<ForceElement> clone() const override { return std::make_shared<PointSpringDamper>(*this); }
  double tension(double stretch, double rate, const VectorX& p) const;
};

// Control line: tension T = F0 + k * delta along the straight line from the
// capsule point to the canopy trailing-edge point; delta is an input channel.
class ControlLine : public ForceElement {
 public:
  int body_a = 0, body_b = 0;
  Vector3 a = Vector3::Zero(), b = Vector3::Zero();
  int input = 0;
  ParamRef F0, k;
  ParamRef gain{-1, 1.0};  // the study's branch switch (0 switches the line force off)
  void apply(const Model&, const ForceContext&, std::vector<Force>&, VectorX&) const override;
  // At fixed inputs a constant tension T stores T * length.
  double potential(const Model&, const ForceContext&) const override;
  std::shared_ptr<ForceElement> clone() const override { return std::make_shared<ControlLine>(*this); }
  double tension(const ForceContext& c) const {
    return gain(c.p) * std::max(0.0, F0(c.p) + k(c.p) * c.u[input]);
  }
};

// A force law written by the user (e.g. in Python; slow path, for
// experiments): law(t, q, v, u, p) returns the body forces (nbodies x 6 rows
// [force, torque] in body frames at the body origins) and joint forces (nv).
class UserForce : public ForceElement {
 public:
  std::function<void(double, const VectorX&, const VectorX&, const VectorX&, const VectorX&, MatrixX&, VectorX&)> law;
  void apply(const Model&, const ForceContext&, std::vector<Force>&, VectorX&) const override;
  std::shared_ptr<ForceElement> clone() const override { return std::make_shared<UserForce>(*this); }
};

// Adds a world-frame force f at a body-fixed point (body frame coordinates)
// to the body's spatial force.
void add_point_force(const Data& data, int body, const Vector3& point, const Vector3& f_world,
                     std::vector<Force>& fext);

// The actuator stage between commanded and effective inputs (the strokes
// that pull the lines and deflect the canopy): dead time, first-order lag,
// and the play that line-guide friction causes. Its states are the lagged
// stroke and the trailing-edge stroke per channel.
class Actuator {
 public:
  std::vector<int> channels;   // input channels it acts on
  bool has_lag = false, has_play = false;
  ParamRef tau, delay, friction, k_line;  // play half-width = friction / k_line
  double tau_play = 0.02;      // how fast the trailing edge follows outside the play [s]
  int n_aux() const { return (int(has_lag) + int(has_play)) * static_cast<int>(channels.size()); }
  // Effective inputs from the commands (inputs at t - delay) and the states.
  void effective(double t, const InputTable& inputs, const VectorX& p, const double* z, VectorX& u) const;
  // z' of the states.
  void rate(double t, const InputTable& inputs, const VectorX& p, const double* z, double* zdot) const;
  // States at rest for the commands at t.
  void steady(double t, const InputTable& inputs, const VectorX& p, double* z) const;
};

struct System {
  Model model;
  std::vector<Constraint> constraints;
  std::vector<std::shared_ptr<const ForceElement>> forces;
  Parameters parameters;
  std::vector<std::string> input_names;
  std::shared_ptr<const Actuator> actuator;  // none: effective inputs = commands

  int n_constraint_rows() const;
  int n_aux() const;  // actuator states, then each force element's
  int input_index(const std::string& name) const;  // throws ModelError naming it
};

// constraints.cpp: g(q) (nc), its velocity Jacobian G (nc x nv) and the
// acceleration bias gamma = dG/dt v (nc), after forward_kinematics(q, v).
void constraint_residual(const System& sys, const Data& data, const VectorX& q, VectorX& g);
void constraint_jacobian(const System& sys, const Data& data, const VectorX& q, MatrixX& G);
// gamma needs forward_kinematics(q, v, 0) (bias accelerations).
void constraint_bias(const System& sys, const Data& data, const VectorX& q, const VectorX& v,
                     VectorX& gamma);
// G v from the points' and axes' velocities (forward_kinematics(q, v) done),
// without G: what the analytic iteration matrix differences along a column.
void constraint_velocity(const System& sys, const Data& data, const VectorX& q, const VectorX& v, VectorX& gv);
// The constraint reactions G^T lambda as body forces (body frames, at the body
// origins, added to fext: -sum J^T fext = -G^T lambda) and, for user
// constraints, as joint forces added to tau.
void constraint_forces(const System& sys, const Data& data, const VectorX& q, const Eigen::Ref<const VectorX>& lambda,
                       std::vector<Force>& fext, VectorX& tau);
// Which constraint a row belongs to, for error messages.
std::string constraint_row_name(const System& sys, int row);

// Sum of all force elements at (t, q, v, z): fext per body and joint forces
// tau; u are the effective inputs, z all auxiliary states (may be null when n_aux is 0).
void apply_forces(const System& sys, Data& data, double t, const VectorX& q, const VectorX& v,
                  const VectorX& u, const VectorX& p, std::vector<Force>& fext, VectorX& tau,
                  const double* z = nullptr);
// Effective inputs at t from the commands and the actuator states.
void effective_inputs(const System& sys, const InputTable& inputs, const VectorX& p, double t, const double* z,
                      VectorX& u);
// Auxiliary-state rates of the force elements (after the kinematics of (q, v, v') are in data).
// All auxiliary-state rates: the actuator's, then the force elements' (after
// the kinematics of (q, v, v') are in data).
void aux_rates(const System& sys, const InputTable& inputs, const Data& data, double t, const VectorX& q,
               const VectorX& v, const VectorX& u, const VectorX& p, const double* z, double* zdot);
// Auxiliary states at rest for the commands at t.
VectorX steady_aux(const System& sys, const InputTable& inputs, const VectorX& p, double t);
double potential_of_forces(const System& sys, Data& data, double t, const VectorX& q,
                           const VectorX& v, const VectorX& u, const VectorX& p);

// lock.cpp: the rigid switch. Every joint but the root is frozen at q_ref;
// the loop constraints and joint force elements go (they act inside one body);
// the actuator stage stays.
System lock_relative_motion(const System& sys, const VectorX& q_ref);
// The locked system's q from the full one's (the root's coordinates).
VectorX locked_configuration(const System& full, const System& locked, const VectorX& q);

}  // namespace alexcore

namespace alexcore {
// constraint_builders.cpp: the joint-like loop closures from primitives.
// Hinge: the points coincide and axis_a (body a frame) stays parallel to
// axis_b (body b frame): 3 + 2 rows.
Constraint hinge_constraint(const std::string& name, int body_a, const Vector3& pa, const Vector3& axis_a,
                            int body_b, const Vector3& pb, const Vector3& axis_b);
// Weld: body a's frame keeps the pose X_ba relative to body b's frame
// (body b = -1: the world): 3 + 3 rows.
Constraint weld_constraint(const std::string& name, int body_a, int body_b, const SE3& X_ba);
}  // namespace alexcore
