// The DAE's iteration matrix against central differences of its residual, on
// a small closed loop with a quaternion joint, a point spring and a joint spring.
#include <gtest/gtest.h>

#include <random>

#include "alexcore/aerodynamics.hpp"
#include "alexcore/algorithms.hpp"
#include "alexcore/dae.hpp"

using namespace alexcore;

namespace {

Inertia box(double mass) {
  Inertia I;
  I.mass = mass;
  I.com = Vector3(0.05, -0.02, 0.1);
  I.I_com = Vector3(0.3, 0.4, 0.5).asDiagonal();
  return I;
}

// A spring-damper from the world origin to a point of body 0.
std::shared_ptr<PointSpringDamper> spring_to_body0(const Vector3& point, double k, double c, double length) {
  auto spring = std::make_shared<PointSpringDamper>();
  spring->body_a = -1;
  spring->body_b = 0;
  spring->b = point;
  spring->stiffness.value = k;
  spring->damping.value = c;
  spring->rest_length.value = length;
  return spring;
}

// A free base carrying a spherical pendulum and a revolute link whose tips
// are tied together: two loops' worth of rows (coincident + distance).
System loop_system() {
  ModelBuilder b;
  b.add_body("base", "world", JointType::FreeFlyer, SE3(), box(3.0));
  b.add_body("ball", "base", JointType::Spherical, SE3(Matrix3::Identity(), Vector3(0, 0, -0.5)), box(1.0));
  b.add_body("arm", "base", JointType::Revolute, SE3(Matrix3::Identity(), Vector3(0.4, 0, -0.5)), box(0.8),
             Vector3(0, 1, 0));
  System sys;
  sys.model = b.build();
  Constraint tie{"tie", {}, nullptr};
  tie.parts.push_back({PrimitiveType::Coincident, 1, 2, Vector3(0.4, 0, -0.6), Vector3(0, 0, -0.6), 0.0});
  tie.parts.push_back({PrimitiveType::Distance, 0, 1, Vector3(0.2, 0.1, 0), Vector3(0, 0, -0.3), 0.9});
  sys.constraints.push_back(tie);
  sys.forces.push_back(spring_to_body0(Vector3(0.1, 0.2, 0.3), 500.0, 20.0, 0.3));
  auto hinge = std::make_shared<JointSpringDamper>();
  hinge->body = 2;
  hinge->stiffness.value = 40.0;
  hinge->damping.value = 3.0;
  sys.forces.push_back(hinge);
  return sys;
}


// Every joint type, every constraint primitive and a user constraint, every
// force element (the parafoil's aerodynamics with gusts, its apparent mass
// with its six filter states, a user force law) and an actuator with lag and
// play: the analytic matrix's parts one by one.
System every_element_system() {
  ModelBuilder b;
  const SE3 down(Matrix3::Identity(), Vector3(0, 0, -0.5));
  b.add_body("capsule", "world", JointType::FreeFlyer, SE3(), box(3.0));
  b.add_body("canopy", "capsule", JointType::Spherical, SE3(Eigen::AngleAxisd(0.3, Vector3(1, 2, 3).normalized()).toRotationMatrix(), Vector3(0.1, 0, -0.5)), box(1.0));
  b.add_body("flap", "canopy", JointType::Revolute, down, box(0.5), Vector3(0, 1, 0));
  b.add_body("slide", "flap", JointType::Prismatic, down, box(0.4), Vector3(1, 0, 1).normalized());
  b.add_body("gimbal", "capsule", JointType::Universal, SE3(Matrix3::Identity(), Vector3(0.4, 0, -0.5)), box(0.8),
             Vector3(1, 0, 0), Vector3(0, 1, 0));
  System sys;
  sys.model = b.build();
  sys.input_names = {"delta_l", "delta_r", "gust_u", "gust_v", "gust_w"};
  Constraint tie{"tie", {}, nullptr};
  tie.parts.push_back({PrimitiveType::Coincident, 3, 4, Vector3(0.4, 0, -0.6), Vector3(0, 0, -0.6), 0.0});
  tie.parts.push_back({PrimitiveType::Distance, 0, 1, Vector3(0.2, 0.1, 0), Vector3(0, 0, -0.3), 0.9});
  tie.parts.push_back({PrimitiveType::Perpendicular, 2, -1, Vector3(1, 0, 0), Vector3(0.3, 0.9, 0.1), 0.0});
  sys.constraints.push_back(tie);
  const Model& m = sys.model;
  const int i_flap = m.joints[2].idx_v, i_slide = m.joints[3].idx_v;
  auto user = std::make_shared<UserConstraint>();
  user->rows = 1;
  user->g = [=](const VectorX& q) { return VectorX::Constant(1, q[m.joints[2].idx_q] + 0.5 * q[m.joints[3].idx_q] - 0.1); };
  user->G = [=](const VectorX&) {
    MatrixX G = MatrixX::Zero(1, m.nv);
    G(0, i_flap) = 1.0, G(0, i_slide) = 0.5;
    return G;
  };
  sys.constraints.push_back({"user", {}, user});

  sys.forces.push_back(spring_to_body0(Vector3(0.1, 0.2, 0.3), 500.0, 20.0, 0.3));
  auto strut = std::make_shared<PointSpringDamper>();
  strut->body_a = 1, strut->body_b = 4, strut->a = Vector3(0.2, 0, 0), strut->b = Vector3(0, 0.1, 0.2);
  strut->stiffness.value = 300.0;
  strut->damping.index = sys.parameters.add("strut_damping", 7.0);
  strut->rest_length.value = 0.2;
  sys.forces.push_back(strut);
  for (int body : {2, 3}) {
    auto spring = std::make_shared<JointSpringDamper>();
    spring->body = body, spring->stiffness.value = 40.0, spring->damping.value = 3.0;
    sys.forces.push_back(spring);
  }
  auto line = std::make_shared<ControlLine>();
  line->body_a = 0, line->body_b = 1, line->a = Vector3(-0.3, 0.1, 0), line->b = Vector3(-0.5, 0.2, 0.1);
  line->input = 0, line->F0.value = 20.0, line->k.value = 300.0;
  sys.forces.push_back(line);
  auto aero = std::make_shared<ParafoilAerodynamics>();
  aero->canopy = 1, aero->capsule = 0, aero->canopy_cg = Vector3(0.1, 0.2, -0.1);
  aero->canopy_axes = Eigen::AngleAxisd(0.2, Vector3::UnitY()).toRotationMatrix();
  aero->wind.speed.value = 3.0, aero->wind.from_deg.value = 40.0, aero->wind.gusts = {2, 3, 4};
  const double coef[ParafoilAerodynamics::n_coef] = {
      20.0, 6.5, 3.0, 1.1, 1000.0, 0.3, 2.5, 0.4, 0.08, 0.07, 0.2, -0.1, -0.05, -0.4, 0.1, 0.02, 0.05, -0.5,
      -1.2, 0.1, 0.04, -0.03, -0.2, 0.03, 0.2, 5.0, 0.5, 0.3, 1, 1, 1, 1, 1, 1, 1};
  for (int k = 0; k < ParafoilAerodynamics::n_coef; ++k) aero->coef[k].value = coef[k];
  aero->coef[ParafoilAerodynamics::Clr].index = sys.parameters.add("Clr", coef[ParafoilAerodynamics::Clr]);
  aero->wind.north.index = sys.parameters.add("wind_north", 1.5);
  sys.forces.push_back(aero);
  auto added = std::make_shared<ApparentMass>();
  added->name = "apparent_mass";
  added->canopy = 1, added->canopy_cg = aero->canopy_cg, added->canopy_axes = aero->canopy_axes;
  added->scale.index = sys.parameters.add("added_mass_scale", 1.2);
  added->a_star.value = 0.1, added->t_star.value = 0.15, added->rho.value = 1.1;
  added->b.value = 6.5, added->c.value = 3.0;
  sys.forces.push_back(added);
  auto law = std::make_shared<UserForce>();
  law->law = [=](double, const VectorX& q, const VectorX& v, const VectorX& u, const VectorX&, MatrixX& F, VectorX& tau) {
    F(4, 0) = 3.0 * std::sin(q[m.joints[4].idx_q]) + v[i_flap] * u[1];
    tau[i_slide] = -2.0 * v[i_slide] * std::abs(v[i_slide]);
  };
  sys.forces.push_back(law);
  auto actuator = std::make_shared<Actuator>();
  actuator->channels = {0, 1};
  actuator->has_lag = actuator->has_play = true;
  actuator->tau.index = sys.parameters.add("tau", 0.3);
  actuator->delay.value = 0.05, actuator->friction.value = 2.0, actuator->k_line.value = 100.0;
  sys.actuator = actuator;
  return sys;
}

// The strokes and gusts of every_element_system: ramps, so that the actuator's lag and play move.
InputTable every_element_inputs(const System& sys) {
  InputTable inputs;
  inputs.names = sys.input_names;
  inputs.t = (VectorX(2) << 0.0, 1.0).finished();
  inputs.u = (MatrixX(2, 5) << 0.1, 0.2, 1.0, -0.5, 0.3, 0.3, 0.05, -1.0, 0.5, 0.2).finished();
  inputs.check();
  return inputs;
}

}  // namespace

// Both iteration matrices against central differences of the residual at a
// random point (multipliers included, so that the reactions' derivatives show).
void expect_matrices_match_central_differences(const System& sys, const VectorX& p, const InputTable& inputs,
                                               double tolerance) {
  DaeWorkspace ws(sys, p, inputs);
  const int N = ws.layout.size();
  std::mt19937 gen(7);
  std::normal_distribution<double> n01;
  VectorX y(N), yp(N), ewt = VectorX::Constant(N, 1e6);
  for (int i = 0; i < N; ++i) y[i] = 0.3 * n01(gen), yp[i] = 0.3 * n01(gen);
  y.head(sys.model.nq) = integrate(sys.model, neutral(sys.model), 0.3 * VectorX::Random(sys.model.nv));
  const double t = 0.1, cj = 37.0, h = 0.01;
  VectorX r(N);
  ASSERT_TRUE(dae_residual(ws, t, y.data(), yp.data(), r.data()));
  const auto central_differences = [&] {
    MatrixX Jfd(N, N);
    const double e = 1e-6;
    VectorX rp(N), rm(N);
    for (int j = 0; j < N; ++j) {
      VectorX ya = y, yb = y, ypa = yp, ypb = yp;
      ya[j] += e, yb[j] -= e, ypa[j] += cj * e, ypb[j] -= cj * e;
      EXPECT_TRUE(dae_residual(ws, t, ya.data(), ypa.data(), rp.data()));
      EXPECT_TRUE(dae_residual(ws, t, yb.data(), ypb.data(), rm.data()));
      Jfd.col(j) = (rp - rm) / (2 * e);
    }
    return Jfd;
  };
  MatrixX Jfd = central_differences();
  const double scale = 1.0 + Jfd.cwiseAbs().maxCoeff();
  MatrixX J(N, N);
  ASSERT_TRUE(dae_jacobian(ws, t, cj, h, y.data(), yp.data(), r.data(), ewt.data(), J.data()));
  EXPECT_LT((J - Jfd).cwiseAbs().maxCoeff(), tolerance * scale);
  // The multiplier columns are exact, not differenced.
  const int ia = ws.layout.ilambda();
  EXPECT_LT((J.rightCols(N - ia) - Jfd.rightCols(N - ia)).cwiseAbs().maxCoeff(), 1e-8 * scale);

  // The analytic matrix leaves out d(T G^T mu)/dq: exact where mu_g = 0, as on the solution.
  MatrixX Ja(N, N);
  y.segment(ws.layout.imu(), ws.layout.nc).setZero();
  ASSERT_TRUE(dae_jacobian_analytic(ws, t, cj, h, y.data(), yp.data(), ewt.data(), Ja.data()));
  Jfd = central_differences();
  Eigen::Index row, col;
  const double worst = (Ja - Jfd).cwiseAbs().maxCoeff(&row, &col);
  EXPECT_LT(worst, tolerance * scale) << "row " << row << ", column " << col << ": " << Ja(row, col)
                                      << " against " << Jfd(row, col);
}

TEST(DaeJacobian, BothMatricesMatchCentralDifferencesOfTheResidual) {
  const System sys = loop_system();
  InputTable inputs;
  inputs.t = VectorX::Zero(1);
  inputs.u = MatrixX::Zero(1, 0);
  inputs.check();
  ASSERT_EQ(DaeLayout(sys).nquat, 2);
  expect_matrices_match_central_differences(sys, VectorX(), inputs, 1e-5);
}

TEST(DaeJacobian, AnalyticMatrixMatchesOnEveryElementType) {
  const System sys = every_element_system();
  const InputTable inputs = every_element_inputs(sys);
  const DaeLayout L(sys);
  ASSERT_EQ(L.nz, 4 + 6);
  ASSERT_EQ(L.nc, 3 + 1 + 1 + 1);
  expect_matrices_match_central_differences(sys, sys.parameters.values, inputs, 1e-5);
}

TEST(DaeSensitivityResidual, MatchesCentralDifferencesAlongEachDirection) {
  // F_y s + F_y' s' + F_p for each parameter of the every-element system at a
  // random point along random directions.
  const System sys = every_element_system();
  const InputTable inputs = every_element_inputs(sys);
  const VectorX p = sys.parameters.values;
  DaeWorkspace ws(sys, p, inputs);
  const DaeLayout& L = ws.layout;
  const int N = L.size(), np = static_cast<int>(p.size());
  ASSERT_EQ(np, 5);
  std::mt19937 gen(11);
  std::normal_distribution<double> n01;
  VectorX y(N), yp(N);
  for (int i = 0; i < N; ++i) y[i] = 0.3 * n01(gen), yp[i] = 0.3 * n01(gen);
  y.head(sys.model.nq) = integrate(sys.model, neutral(sys.model), 0.3 * VectorX::Random(sys.model.nv));
  std::vector<VectorX> S(np, VectorX(N)), Sp(np, VectorX(N)), out(np, VectorX(N));
  std::vector<const double*> s, sp;
  std::vector<double*> o;
  std::vector<int> parameters;
  std::vector<double> eps;
  for (int k = 0; k < np; ++k) {
    for (int i = 0; i < N; ++i) S[k][i] = n01(gen), Sp[k][i] = n01(gen);
    s.push_back(S[k].data()), sp.push_back(Sp[k].data()), o.push_back(out[k].data());
    parameters.push_back(k);
    eps.push_back(1e-7 * parameter_scale(p[k]));
  }
  const double t = 0.1;
  VectorX r(N), rp(N), rm(N);
  ASSERT_TRUE(dae_residual(ws, t, y.data(), yp.data(), r.data()));
  ASSERT_TRUE(dae_sensitivity_residual(ws, t, y.data(), yp.data(), r.data(), parameters, eps, s.data(), sp.data(), o.data()));
  for (int k = 0; k < np; ++k) {
    const double e = 1e-6;
    DaeWorkspace wp(sys, p, inputs), wm(sys, p, inputs);
    wp.p[k] += e * parameter_scale(p[k]), wm.p[k] -= e * parameter_scale(p[k]);
    const VectorX ya = y + e * parameter_scale(p[k]) * S[k], yb = y - e * parameter_scale(p[k]) * S[k];
    const VectorX ypa = yp + e * parameter_scale(p[k]) * Sp[k], ypb = yp - e * parameter_scale(p[k]) * Sp[k];
    ASSERT_TRUE(dae_residual(wp, t, ya.data(), ypa.data(), rp.data()));
    ASSERT_TRUE(dae_residual(wm, t, yb.data(), ypb.data(), rm.data()));
    const VectorX central = (rp - rm) / (2 * e * parameter_scale(p[k]));
    const double scale = 1.0 + central.cwiseAbs().maxCoeff();
    Eigen::Index row;
    const double worst = (out[k] - central).cwiseAbs().maxCoeff(&row);
    EXPECT_LT(worst, 1e-5 * scale) << sys.parameters.names[k] << ", row " << row << ": " << out[k][row]
                                   << " against " << central[row];
  }
}

TEST(InputTable, KinksAreWhereASlopeChanges) {
  // A hold, a ramp at uneven spacing, a hold; the second channel constant.
  InputTable in;
  in.names = {"a", "b"};
  in.t = (VectorX(7) << 0.0, 1.0, 2.0, 2.5, 3.5, 4.0, 5.0).finished();
  in.u = MatrixX::Constant(7, 2, 0.3);
  in.u.col(0) << 0.0, 0.0, 0.0, 0.05, 0.15, 0.2, 0.2;  // slope 0.1 from t = 2 to 4
  in.check();
  const std::vector<double> k = in.kinks();
  ASSERT_EQ(k.size(), 2u);
  EXPECT_EQ(k[0], 2.0);
  EXPECT_EQ(k[1], 4.0);
  in.u.col(0).setConstant(0.1);
  EXPECT_TRUE(in.kinks().empty());
}

TEST(Simulate, StopsOnAnInputKinkAfterALongRest) {
  // A free body at rest without gravity: the local error is zero, the step
  // grows geometrically, and without stops the integrator stepped across the
  // short pull at t = 20 s and ended at rest.
  ModelBuilder b;
  b.set_gravity(Vector3::Zero());
  b.add_body("body", "world", JointType::FreeFlyer, SE3(), box(2.0));
  System sys;
  sys.model = b.build();
  sys.input_names = {"pull"};
  auto line = std::make_shared<ControlLine>();
  line->body_a = -1;
  line->a = Vector3(10.0, 0.0, 0.0);
  line->body_b = 0;
  line->input = 0;
  line->F0.value = 0.0;
  line->k.value = 50.0;
  sys.forces.push_back(line);
  InputTable in;
  in.names = {"pull"};
  in.t = (VectorX(4) << 0.0, 20.0, 20.05, 20.1).finished();
  in.u = (MatrixX(4, 1) << 0.0, 0.0, 1.0, 0.0).finished();  // 2.5 N s of impulse
  in.check();
  const State x0{neutral(sys.model), VectorX::Zero(sys.model.nv), VectorX()};
  const VectorX t_out = (VectorX(2) << 0.0, 30.0).finished();
  const Trajectory tr = simulate(sys, VectorX(), in, x0, t_out);
  // The body origin's x velocity after the impulse: that of the centre of
  // mass, 1.25 m/s, to within the spin the off-centre pull gives it.
  EXPECT_NEAR(tr.v(1, 0), 2.5 / 2.0, 0.05);
}

TEST(Simulate, InitialSensitivityAlongAFastTurningTrimStaysOnTheUnitQuaternions) {
  // A trim attitude that turns with a parameter of scale 1000 (its difference step 1e-3): dq0/dp
  // of 2 in a quaternion coordinate moves it by 2e-3 and the quaternion off the unit sphere by
  // 2e-6, which consistent_state refused (fitted wind plus riser stiffness on a dev record).
  ModelBuilder b;
  b.add_body("body", "world", JointType::FreeFlyer, SE3(), box(2.0));
  System sys;
  sys.model = b.build();
  sys.parameters.add("k", 1000.0);
  auto spring = spring_to_body0(Vector3(0.1, 0.0, 0.0), 0.0, 5.0, 0.5);
  spring->stiffness.index = 0;  // the parameter k
  sys.forces.push_back(spring);
  const State x0{neutral(sys.model), VectorX::Zero(sys.model.nv), VectorX()};
  State dx0{VectorX::Zero(sys.model.nq), VectorX::Zero(sys.model.nv), VectorX()};
  dx0.q[3] = 2.0;  // the quaternion's x
  const SensitivityRequest req{{0}, {dx0}};
  InputTable in;
  in.t = (VectorX(2) << 0.0, 1.0).finished();
  in.u = MatrixX::Zero(2, 0);
  const VectorX t_out = (VectorX(2) << 0.0, 0.1).finished();
  // The start must be accepted; the integrator may then give up on a sensitivity this large
  // (IDAS' corrector, a SimulationError), which is not what this test is about.
  try {
    simulate(sys, sys.parameters.values, in, x0, t_out, SimulationOptions(), &req);
  } catch (const ModelError& e) {
    FAIL() << e.what();
  } catch (const SimulationError&) {
  }
}

TEST(DaeLayout, NamesEveryEntry) {
  // Messages name what an entry is: the joint and coordinate, the element's
  // state, the constraint of a multiplier.
  const System sys = every_element_system();
  const DaeLayout L(sys);
  EXPECT_EQ(dae_variable_name(sys, L, 4), "q[4] of joint 'capsule'");
  EXPECT_EQ(dae_variable_name(sys, L, L.iv() + sys.model.joints[2].idx_v), "v[0] of joint 'flap'");
  EXPECT_EQ(dae_variable_name(sys, L, L.iz() + 1), "actuator state 1");
  EXPECT_EQ(dae_variable_name(sys, L, L.iz() + 4 + 5), "auxiliary state 5 of force element 'apparent_mass'");
  EXPECT_EQ(dae_variable_name(sys, L, L.ilambda() + 5), "lambda of constraint 'user'");
  EXPECT_EQ(dae_variable_name(sys, L, L.imu()), "mu of constraint 'tie'");
  EXPECT_EQ(dae_variable_name(sys, L, L.imu() + L.nc + 1), "quaternion multiplier 1");
}

#ifndef NDEBUG
namespace {
// A force element that breaks the analytic matrix's contract: it reads the
// joint placement liMi, which the matrix does not move along a column.
class ReadsTheJointPlacement : public ForceElement {
 public:
  void apply(const Model&, const ForceContext& c, std::vector<Force>& fext, VectorX&) const override {
    fext[0].tail<3>() += Vector3(0.0, 50.0 * c.data.liMi[0].R(0, 2), 0.0);
  }
  std::shared_ptr<ForceElement> clone() const override { return std::make_shared<ReadsTheJointPlacement>(*this); }
};
}  // namespace

TEST(DaeJacobian, DebugBuildsNameWhereTheAnalyticMatrixDisagrees) {
  ModelBuilder b;
  b.add_body("arm", "world", JointType::Revolute, SE3(), box(1.0), Vector3(0, 1, 0));
  System sys;
  sys.model = b.build();
  sys.forces.push_back(std::make_shared<ReadsTheJointPlacement>());
  InputTable inputs;
  inputs.t = VectorX::Zero(1);
  inputs.u = MatrixX::Zero(1, 0);
  inputs.check();
  const State x{VectorX::Constant(1, 0.3), VectorX::Zero(1), {}};
  const VectorX t_out = VectorX::LinSpaced(11, 0.0, 1.0);
  try {
    simulate(sys, VectorX(), inputs, x, t_out);
    FAIL() << "no SimulationError";
  } catch (const SimulationError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("at t = "), std::string::npos) << m;
    EXPECT_NE(m.find("the analytic iteration matrix disagrees with the difference quotients: "
                     "d(equation of v[0] of joint 'arm')/d(q[0] of joint 'arm')"), std::string::npos) << m;
  }
  SimulationOptions reference;
  reference.iteration_matrix = IterationMatrix::DifferenceQuotients;
  EXPECT_NO_THROW(simulate(sys, VectorX(), inputs, x, t_out, reference));
}
#endif
