// The DAE's iteration matrix against central differences of its residual, on
// a small closed loop with a quaternion joint, a point spring and a joint spring.
#include <gtest/gtest.h>

#include <random>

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

}  // namespace

TEST(DaeJacobian, MatchesCentralDifferencesOfTheResidual) {
  const System sys = loop_system();
  const VectorX p;
  InputTable inputs;
  inputs.t = VectorX::Zero(1);
  inputs.u = MatrixX::Zero(1, 0);
  inputs.check();
  DaeWorkspace ws(sys, p, inputs);
  const int N = ws.layout.size();
  ASSERT_EQ(ws.layout.nquat, 2);
  std::mt19937 gen(7);
  std::normal_distribution<double> n01;
  VectorX y(N), yp(N), ewt = VectorX::Constant(N, 1e6);
  for (int i = 0; i < N; ++i) y[i] = 0.3 * n01(gen), yp[i] = 0.3 * n01(gen);
  y.head(sys.model.nq) = integrate(sys.model, neutral(sys.model), 0.3 * VectorX::Random(sys.model.nv));
  const double t = 0.1, cj = 37.0, h = 0.01;
  VectorX r(N), rp(N), rm(N);
  ASSERT_TRUE(dae_residual(ws, t, y.data(), yp.data(), r.data()));
  MatrixX J(N, N);
  ASSERT_TRUE(dae_jacobian(ws, t, cj, h, y.data(), yp.data(), r.data(), ewt.data(), J.data()));
  MatrixX Jfd(N, N);
  const double e = 1e-6;
  for (int j = 0; j < N; ++j) {
    VectorX ya = y, yb = y, ypa = yp, ypb = yp;
    ya[j] += e, yb[j] -= e, ypa[j] += cj * e, ypb[j] -= cj * e;
    ASSERT_TRUE(dae_residual(ws, t, ya.data(), ypa.data(), rp.data()));
    ASSERT_TRUE(dae_residual(ws, t, yb.data(), ypb.data(), rm.data()));
    Jfd.col(j) = (rp - rm) / (2 * e);
  }
  EXPECT_LT((J - Jfd).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + Jfd.cwiseAbs().maxCoeff()));
  // The multiplier columns are exact, not differenced.
  const int ia = ws.layout.ilambda();
  EXPECT_LT((J.rightCols(N - ia) - Jfd.rightCols(N - ia)).cwiseAbs().maxCoeff(), 1e-8 * (1.0 + Jfd.cwiseAbs().maxCoeff()));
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
