// Parafoil-load aerodynamics (reference sheet section 3) as force elements.
#pragma once

#include <array>

#include "alexcore/system.hpp"

namespace alexcore {

// International Standard Atmosphere, troposphere: density at altitude h [m].
double isa_density(double altitude_m);

// The air velocity at a body-fixed point: steady wind (speed, from-direction)
// plus gusts given in heading axes (along the capsule's heading, right, down)
// as input channels, turned by the capsule's current heading.
struct WindModel {
  ParamRef speed, from_deg;
  ParamRef north, east;  // added components [m/s] (what a fit estimates: linear, well scaled)
  std::array<int, 3> gusts = {-1, -1, -1};  // input channels of the gusts (u, v, w), -1: none
  Vector3 at(const VectorX& p, const VectorX& u, double capsule_heading) const;
};

// Canopy forces and moments at the canopy CG in canopy axes from alpha,
// beta, non-dimensional rates and the brake deflections delta_s, delta_a from
// the strokes; capsule drag and rotational damping. Parameters are addressed
// by the reference sheet's names (see `parameter_names`).
class ParafoilAerodynamics : public ForceElement {
 public:
  int canopy = -1, capsule = 0;
  Vector3 canopy_cg = Vector3::Zero();            // canopy body frame
  Matrix3 canopy_axes = Matrix3::Identity();      // canopy axes in the canopy body frame
  int delta_l = 0, delta_r = 1;                   // effective stroke inputs
  WindModel wind;
  bool isa = false;                               // else constant density `rho`
  // Coefficients and constants, in the order of parameter_names().
  enum Coef { S, b, c, rho, h0_agl, CL0, CLa, CLds, CD0, K_ind, CDds, CYb, Clb, Clp, Clr, Clda, Cm0, Cma, Cmq,
              Cmds, Cnb, Cnp, Cnr, Cnda, CdS_load, c_rot_load, delta_max, cd_psi2, sw_side_force, sw_roll_moment,
              sw_pitch_moment, sw_yaw_moment, sw_capsule_drag, sw_lift, sw_drag, n_coef };
  std::array<ParamRef, n_coef> coef;

  static const std::vector<std::string>& parameter_names();
  void apply(const Model&, const ForceContext&, std::vector<Force>&, VectorX&) const override;
  std::shared_ptr<ForceElement> clone() const override { return std::make_shared<ParafoilAerodynamics>(*this); }

  // The canopy's air data (for sensors, trim reports and tests).
  struct AirData {
    double V, alpha, beta, qbar, rho, delta_s, delta_a;
    Vector3 rates, va, wind;  // canopy axes; va: canopy CG air velocity; wind: world
  };
  AirData air_data(const Model&, const ForceContext&) const;

 private:
  double get(Coef k, const VectorX& p) const { return coef[k](p); }
};

// The air data of the system's parafoil (its first ParafoilAerodynamics
// element) at (t, q, v), the actuator states at rest for the inputs at t.
// Throws ModelError if the system has no parafoil.
ParafoilAerodynamics::AirData canopy_air_data(const System& sys, const VectorX& p, const InputTable& inputs,
                                              double t, const VectorX& q, const VectorX& v);

// Lissaman-Brown apparent masses and inertias of the canopy, acting on the
// canopy CG's acceleration and angular acceleration in canopy axes, both
// low-passed (6 auxiliary states).
class ApparentMass : public ForceElement {
 public:
  int canopy = -1;
  Vector3 canopy_cg = Vector3::Zero();
  Matrix3 canopy_axes = Matrix3::Identity();
  ParamRef scale, a_star, t_star, rho, b, c;
  double tau = 0.02;
  // diag(A, B, C, IA, IB, IC) for the parameter values.
  static Vector6 coefficients(double rho, double b, double c, double a_star, double t_star);
  int n_aux() const override { return 6; }
  void apply(const Model&, const ForceContext&, std::vector<Force>&, VectorX&) const override;
  void aux_rate(const Model&, const ForceContext&, double* zdot) const override;
  std::shared_ptr<ForceElement> clone() const override { return std::make_shared<ApparentMass>(*this); }
};

}  // namespace alexcore
