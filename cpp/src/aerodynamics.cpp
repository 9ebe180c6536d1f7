#include <cmath>

#include "alexcore/aerodynamics.hpp"
#include "alexcore/algorithms.hpp"

namespace alexcore {

double isa_density(double h) {
  const double T = 288.15 - 0.0065 * h;
  return 1.225 * std::pow(T / 288.15, 4.2559);
}

Vector3 WindModel::at(const VectorX& p, const VectorX& u, double heading) const {
  const double from = from_deg(p) * M_PI / 180.0;
  Vector3 w(-speed(p) * std::cos(from) + north(p), -speed(p) * std::sin(from) + east(p), 0.0);  // blowing from `from`
  if (gusts[0] >= 0) {
    const double ch = std::cos(heading), sh = std::sin(heading);
    const double gu = u[gusts[0]], gv = u[gusts[1]], gw = u[gusts[2]];
    w += Vector3(ch * gu - sh * gv, sh * gu + ch * gv, gw);
  }
  return w;
}

const std::vector<std::string>& ParafoilAerodynamics::parameter_names() {
  static const std::vector<std::string> names = {
      "S", "b", "c", "rho", "h0_agl", "CL0", "CLa", "CLds", "CD0", "K_ind", "CDds", "CYb", "Clb", "Clp",
      "Clr", "Clda", "Cm0", "Cma", "Cmq", "Cmds", "Cnb", "Cnp", "Cnr", "Cnda", "CdS_load", "c_rot_load",
      "delta_max", "cd_psi2", "sw_side_force", "sw_roll_moment", "sw_pitch_moment", "sw_yaw_moment",
      "sw_capsule_drag", "sw_lift", "sw_drag"};
  return names;
}

namespace {
double heading_of(const Matrix3& R) { return std::atan2(R(1, 0), R(0, 0)); }
void add_moment(const Data& d, int body, const Vector3& m_world, std::vector<Force>& fext) {
  fext[body].tail<3>() += d.oMi[body].R.transpose() * m_world;
}
}  // namespace

ParafoilAerodynamics::AirData ParafoilAerodynamics::air_data(const Model&, const ForceContext& x) const {
  const Data& d = x.data;
  const VectorX& p = x.p;
  AirData a;
  const Matrix3 Rc = d.oMi[canopy].R * canopy_axes;
  a.wind = wind.at(p, x.u, heading_of(d.oMi[capsule].R));
  a.va = Rc.transpose() * (point_velocity(d, canopy, canopy_cg) - a.wind);
  const Vector3& va = a.va;
  a.V = std::max(va.norm(), 1e-6);
  a.alpha = std::atan2(va.z(), va.x());
  a.beta = std::asin(std::clamp(va.y() / a.V, -1.0, 1.0));
  const double altitude = get(h0_agl, p) - d.oMi[canopy].act_point(canopy_cg).z();
  a.rho = isa ? isa_density(altitude) : get(rho, p);
  a.qbar = 0.5 * a.rho * a.V * a.V;
  a.rates = canopy_axes.transpose() * d.v[canopy].tail<3>();
  const double dmax = get(delta_max, p);
  const double dl = x.u[delta_l], dr = x.u[delta_r];
  a.delta_s = std::clamp((dl + dr) / (2.0 * dmax), 0.0, 1.0);
  a.delta_a = std::clamp((dr - dl) / dmax, -1.0, 1.0);
  return a;
}

ParafoilAerodynamics::AirData canopy_air_data(const System& sys, const VectorX& p, const InputTable& inputs,
                                              double t, const VectorX& q, const VectorX& v) {
  for (const auto& e : sys.forces) {
    const auto* aero = dynamic_cast<const ParafoilAerodynamics*>(e.get());
    if (!aero) continue;
    Data data(sys.model);
    forward_kinematics(sys.model, data, q, v);
    const VectorX z = steady_aux(sys, inputs, p, t);
    VectorX u;
    effective_inputs(sys, inputs, p, t, z.data(), u);
    return aero->air_data(sys.model, ForceContext{t, q, v, u, p, data, nullptr});
  }
  throw ModelError("the system has no parafoil aerodynamics element, so no air data");
}

void ParafoilAerodynamics::apply(const Model& model, const ForceContext& x, std::vector<Force>& fext,
                                 VectorX&) const {
  const Data& d = x.data;
  const VectorX& p = x.p;
  const AirData a = air_data(model, x);
  const double area = get(Coef::S, p), span = get(Coef::b, p), chord = get(Coef::c, p);
  const double ph = a.rates.x() * span / (2.0 * a.V), qh = a.rates.y() * chord / (2.0 * a.V),
               rh = a.rates.z() * span / (2.0 * a.V);
  const Matrix3 Rc = d.oMi[canopy].R * canopy_axes;
  const Matrix3 R_rel = d.oMi[capsule].R.transpose() * Rc;
  const double psi_rel = std::atan2(R_rel(1, 0), R_rel(0, 0));

  const double CL = get(CL0, p) + get(CLa, p) * a.alpha + get(CLds, p) * a.delta_s;
  const double CD = get(CD0, p) + get(K_ind, p) * CL * CL + get(CDds, p) * a.delta_s +
                    get(cd_psi2, p) * psi_rel * psi_rel;
  const double CY = get(CYb, p) * a.beta;
  const double Cl = get(Clb, p) * a.beta + get(Clp, p) * ph + get(Clr, p) * rh + get(Clda, p) * a.delta_a;
  const double Cm = get(Cm0, p) + get(Cma, p) * a.alpha + get(Cmq, p) * qh + get(Cmds, p) * a.delta_s;
  const double Cn = get(Cnb, p) * a.beta + get(Cnp, p) * ph + get(Cnr, p) * rh + get(Cnda, p) * a.delta_a;

  // Lift is normal to the airspeed in the canopy x-z plane, drag along -airspeed.
  const Vector3& va = a.va;
  const Vector3 e_v = va / a.V;
  const double uw = std::hypot(va.x(), va.z());
  const Vector3 e_l = uw > 1e-9 ? Vector3(va.z() / uw, 0.0, -va.x() / uw) : Vector3(0, 0, -1);
  const double qS = a.qbar * area;
  const Vector3 F = qS * (get(sw_lift, p) * CL * e_l - get(sw_drag, p) * CD * e_v +
                          get(sw_side_force, p) * CY * Vector3::UnitY());
  const Vector3 M = qS * Vector3(get(sw_roll_moment, p) * span * Cl, get(sw_pitch_moment, p) * chord * Cm,
                                 get(sw_yaw_moment, p) * span * Cn);
  add_point_force(d, canopy, canopy_cg, Rc * F, fext);
  add_moment(d, canopy, Rc * M, fext);

  // Capsule: drag at its CG (the body origin) and rotational damping.
  const Vector3 vc = point_velocity(d, capsule, Vector3::Zero()) - a.wind;
  add_point_force(d, capsule, Vector3::Zero(),
                  -get(sw_capsule_drag, p) * 0.5 * a.rho * get(CdS_load, p) * vc.norm() * vc, fext);
  fext[capsule].tail<3>() -= get(c_rot_load, p) * d.v[capsule].tail<3>();
}

Vector6 ApparentMass::coefficients(double rho, double b, double c, double as, double ts) {
  const double AR = b / c, t = ts * c, a = as * b, ar = AR / (1.0 + AR);
  Vector6 k;
  k << 0.666 * rho * (1.0 + 8.0 * as * as / 3.0) * t * t * b,
      0.267 * rho * (t * t + 2.0 * a * a * (1.0 - ts * ts)) * c,
      0.785 * rho * std::sqrt(1.0 + 2.0 * as * as * (1.0 - ts * ts)) * ar * c * c * b,
      0.055 * rho * ar * c * c * b * b * b,
      0.0308 * rho * ar * (1.0 + M_PI / 6.0 * (1.0 + AR) * AR * as * as * ts * ts) * c * c * c * c * b,
      0.0555 * rho * (1.0 + 8.0 * as * as) * t * t * b * b * b;
  return k;
}

void ApparentMass::apply(const Model&, const ForceContext& x, std::vector<Force>& fext, VectorX&) const {
  const Data& d = x.data;
  const Vector6 k = scale(x.p) * coefficients(rho(x.p), b(x.p), c(x.p), a_star(x.p), t_star(x.p));
  const Matrix3 Rc = d.oMi[canopy].R * canopy_axes;
  const Vector3 F = -k.head<3>().cwiseProduct(Eigen::Map<const Vector3>(x.z));
  const Vector3 M = -k.tail<3>().cwiseProduct(Eigen::Map<const Vector3>(x.z + 3));
  add_point_force(d, canopy, canopy_cg, Rc * F, fext);
  fext[canopy].tail<3>() += d.oMi[canopy].R.transpose() * (Rc * M);
}

void ApparentMass::aux_rate(const Model&, const ForceContext& x, double* zdot) const {
  const Data& d = x.data;
  const Matrix3 Rc = d.oMi[canopy].R * canopy_axes;
  const Vector3 acc = Rc.transpose() * point_acceleration(d, canopy, canopy_cg);
  const Vector3 alpha = canopy_axes.transpose() * d.a[canopy].tail<3>();
  for (int i = 0; i < 3; ++i) {
    zdot[i] = (acc[i] - x.z[i]) / tau;
    zdot[3 + i] = (alpha[i] - x.z[3 + i]) / tau;
  }
}

}  // namespace alexcore
