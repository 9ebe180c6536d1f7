#include "alexcore/algorithms.hpp"
#include "alexcore/system.hpp"

namespace alexcore {

void add_point_force(const Data& data, int body, const Vector3& point, const Vector3& f_world,
                     std::vector<Force>& fext) {
  if (body < 0) return;  // the world takes it
  const Vector3 f = data.oMi[body].R.transpose() * f_world;
  fext[body].head<3>() += f;
  fext[body].tail<3>() += point.cross(f);
}

namespace {
struct LineState {
  Vector3 u;       // unit vector from b to a
  double length;   // |p_a - p_b|
  double rate;     // d length / dt
};
LineState line_state(const Data& d, int body_a, const Vector3& a, int body_b, const Vector3& b) {
  const Vector3 pa = body_a < 0 ? a : d.oMi[body_a].act_point(a);
  const Vector3 pb = body_b < 0 ? b : d.oMi[body_b].act_point(b);
  const Vector3 va = body_a < 0 ? Vector3::Zero() : point_velocity(d, body_a, a);
  const Vector3 vb = body_b < 0 ? Vector3::Zero() : point_velocity(d, body_b, b);
  LineState s;
  s.length = (pa - pb).norm();
  s.u = s.length > 1e-12 ? Vector3((pa - pb) / s.length) : Vector3::UnitZ();
  s.rate = s.u.dot(va - vb);
  return s;
}
// Tension T pulls a towards b and b towards a.
void apply_tension(const Data& d, int body_a, const Vector3& a, int body_b, const Vector3& b,
                   const Vector3& u, double T, std::vector<Force>& fext) {
  add_point_force(d, body_a, a, -T * u, fext);
  add_point_force(d, body_b, b, T * u, fext);
}
}  // namespace

void JointSpringDamper::apply(const Model& model, const ForceContext& c, std::vector<Force>&,
                              VectorX& tau) const {
  const Joint& j = model.joints[body];
  double t = -damping(c.p) * c.v[j.idx_v + dof];
  if (j.nq == j.nv) t -= stiffness(c.p) * (c.q[j.idx_q + dof] - q_ref(c.p));
  tau[j.idx_v + dof] += t;
}

double JointSpringDamper::potential(const Model& model, const ForceContext& c) const {
  const Joint& j = model.joints[body];
  if (j.nq != j.nv) return 0.0;
  const double e = c.q[j.idx_q + dof] - q_ref(c.p);
  return 0.5 * stiffness(c.p) * e * e;
}

double PointSpringDamper::tension(double stretch, double rate, const VectorX& p) const {
  double T;
  if (curve_x.size() >= 2) {
    const int n = static_cast<int>(curve_x.size());
    int i = 0;
    while (i < n - 2 && curve_x[i + 1] < stretch) ++i;
    const double s = (stretch - curve_x[i]) / (curve_x[i + 1] - curve_x[i]);  // extrapolates linearly
    T = curve_f[i] + s * (curve_f[i + 1] - curve_f[i]);
  } else {
    T = stiffness(p) * stretch;
  }
  T += damping(p) * rate;
  return tension_only ? std::max(T, 0.0) : T;
}

void PointSpringDamper::apply(const Model&, const ForceContext& c, std::vector<Force>& fext,
                              VectorX&) const {
  const LineState s = line_state(c.data, body_a, a, body_b, b);
  apply_tension(c.data, body_a, a, body_b, b, s.u, tension(s.length - rest_length(c.p), s.rate, c.p), fext);
}

double PointSpringDamper::potential(const Model&, const ForceContext& c) const {
  const LineState s = line_state(c.data, body_a, a, body_b, b);
  const double e = s.length - rest_length(c.p);
  if (curve_x.size() >= 2 || (tension_only && e < 0.0)) return 0.0;
  return 0.5 * stiffness(c.p) * e * e;
}

void ControlLine::apply(const Model&, const ForceContext& c, std::vector<Force>& fext,
                        VectorX&) const {
  const LineState s = line_state(c.data, body_a, a, body_b, b);
  apply_tension(c.data, body_a, a, body_b, b, s.u, tension(c), fext);  // a line cannot push: T >= 0
}

double ControlLine::potential(const Model&, const ForceContext& c) const {
  return tension(c) * line_state(c.data, body_a, a, body_b, b).length;
}

void UserForce::apply(const Model& model, const ForceContext& c, std::vector<Force>& fext, VectorX& tau) const {
  MatrixX F = MatrixX::Zero(model.nbodies(), 6);
  VectorX t = VectorX::Zero(model.nv);
  law(c.t, normalize(model, c.q), c.v, c.u, c.p, F, t);  // users see unit quaternions
  if (F.rows() != model.nbodies() || F.cols() != 6 || t.size() != model.nv)
    throw ModelError("force '" + name + "': the force law must return (nbodies x 6) body forces and nv joint forces");
  for (int i = 0; i < model.nbodies(); ++i) fext[i] += F.row(i).transpose();
  tau += t;
}

void apply_forces(const System& sys, Data& data, double t, const VectorX& q, const VectorX& v,
                  const VectorX& u, const VectorX& p, std::vector<Force>& fext, VectorX& tau,
                  const double* z) {
  for (Force& f : fext) f.setZero();
  tau.setZero(sys.model.nv);
  int offset = sys.actuator ? sys.actuator->n_aux() : 0;  // the elements' states follow the actuator's
  for (const auto& e : sys.forces) {
    const ForceContext ctx{t, q, v, u, p, data, z ? z + offset : nullptr};
    e->apply(sys.model, ctx, fext, tau);
    offset += e->n_aux();
  }
}

void aux_rates(const System& sys, const InputTable& inputs, const Data& data, double t, const VectorX& q,
               const VectorX& v, const VectorX& u, const VectorX& p, const double* z, double* zdot) {
  int offset = 0;
  if (sys.actuator) {
    sys.actuator->rate(t, inputs, p, z, zdot);
    offset = sys.actuator->n_aux();
  }
  for (const auto& e : sys.forces) {
    const ForceContext ctx{t, q, v, u, p, data, z + offset};
    e->aux_rate(sys.model, ctx, zdot + offset);
    offset += e->n_aux();
  }
}

double potential_of_forces(const System& sys, Data& data, double t, const VectorX& q,
                           const VectorX& v, const VectorX& u, const VectorX& p) {
  forward_kinematics(sys.model, data, q, v);
  const ForceContext ctx{t, q, v, u, p, data};
  double U = 0.0;
  for (const auto& e : sys.forces) U += e->potential(sys.model, ctx);
  return U;
}

}  // namespace alexcore

namespace alexcore {
VectorX steady_aux(const System& sys, const InputTable& inputs, const VectorX& p, double t) {
  VectorX z = VectorX::Zero(sys.n_aux());
  if (sys.actuator) sys.actuator->steady(t, inputs, p, z.data());
  return z;
}
}  // namespace alexcore
