// The multibody core on small trees built here: dynamics identities, Jacobians
// against finite differences, the configuration manifold, model checks and
// serialization. (The cross-checks against Pinocchio and MuJoCo are in Python.)
#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <random>
#include <string>

#include "alexcore/algorithms.hpp"
#include "alexcore/serialization.hpp"

using namespace alexcore;

namespace {

struct Rng {
  std::mt19937 gen{42};
  std::normal_distribution<double> n01;
  double operator()() { return n01(gen); }
  VectorX vector(int n) {
    VectorX x(n);
    for (auto& e : x) e = (*this)();
    return x;
  }
  Vector3 vec3() { return Vector3((*this)(), (*this)(), (*this)()); }
};

Inertia inertia(Rng& rng, double mass) {
  Inertia I;
  I.mass = mass;
  I.com = 0.2 * rng.vec3();
  const Matrix3 R = exp3(rng.vec3());
  I.I_com = R * Vector3(0.6, 0.8, 1.1).asDiagonal() * R.transpose();
  return I;
}

// A tree with every joint type: root of the given type, then a branching chain.
Model every_joint_tree(JointType root = JointType::FreeFlyer) {
  Rng rng;
  ModelBuilder b;
  const auto placement = [&] { return SE3(exp3(0.7 * rng.vec3()), 0.4 * rng.vec3()); };
  b.add_body("base", "world", root, root == JointType::FreeFlyer ? SE3() : placement(), inertia(rng, 3.0),
             rng.vec3());
  b.add_body("rev", "base", JointType::Revolute, placement(), inertia(rng, 1.0), rng.vec3());
  b.add_body("pri", "rev", JointType::Prismatic, placement(), inertia(rng, 0.5), rng.vec3());
  const Vector3 a1 = rng.vec3().normalized();
  b.add_body("uni", "base", JointType::Universal, placement(), inertia(rng, 0.7), a1,
             a1.cross(rng.vec3()));
  b.add_body("sph", "uni", JointType::Spherical, placement(), inertia(rng, 0.9));
  b.add_body("fix", "sph", JointType::Fixed, placement(), inertia(rng, 0.3));
  b.add_body("tip", "fix", JointType::Revolute, placement(), inertia(rng, 0.4), rng.vec3());
  return b.build();
}

VectorX random_configuration(const Model& m, Rng& rng) {
  return integrate(m, neutral(m), rng.vector(m.nv));
}

double max_abs(const MatrixX& x) { return x.cwiseAbs().maxCoeff(); }

// A message thrown by f, or "" if none.
template <class F>
std::string model_error(F f) {
  try {
    f();
  } catch (const ModelError& e) {
    return e.what();
  }
  return "";
}

class Trees : public ::testing::TestWithParam<JointType> {};

TEST_P(Trees, RneaIsCrbaPlusNonlinearEffects) {
  const Model m = every_joint_tree(GetParam());
  Data d(m);
  Rng rng;
  for (int k = 0; k < 5; ++k) {
    const VectorX q = random_configuration(m, rng), v = rng.vector(m.nv), a = rng.vector(m.nv);
    const VectorX tau = rnea(m, d, q, v, a);
    const VectorX h = nonlinear_effects(m, d, q, v);
    const MatrixX M = crba(m, d, q);
    EXPECT_LT(max_abs(M * a + h - tau), 1e-10 * (1 + max_abs(tau)));
    EXPECT_EQ(max_abs(M - M.transpose()), 0.0);
    EXPECT_EQ(Eigen::LLT<MatrixX>(M).info(), Eigen::Success);  // positive definite
  }
}

TEST_P(Trees, AbaInvertsRnea) {
  const Model m = every_joint_tree(GetParam());
  Data d(m);
  Rng rng;
  for (int k = 0; k < 5; ++k) {
    const VectorX q = random_configuration(m, rng), v = rng.vector(m.nv), a = rng.vector(m.nv);
    std::vector<Force> fext(m.nbodies());
    for (auto& f : fext) f = Force(rng.vector(6));
    const VectorX tau = rnea(m, d, q, v, a, &fext);
    EXPECT_LT(max_abs(aba(m, d, q, v, tau, &fext) - a), 1e-9 * (1 + max_abs(a)));
  }
}

// Columns of the Jacobians against central differences of forward kinematics
// along q (+) eps e_k on the manifold.
TEST_P(Trees, JacobiansMatchFiniteDifferences) {
  const Model m = every_joint_tree(GetParam());
  Data d(m), dp(m), dm(m);
  Rng rng;
  const VectorX q = random_configuration(m, rng);
  const double eps = 1e-6;
  forward_kinematics(m, d, q);
  for (int body = 0; body < m.nbodies(); ++body) {
    const Vector3 point = rng.vec3();
    MatrixX Jp, Jl, Jw, Ja;
    point_jacobian(m, d, body, point, Jp);
    body_jacobian(m, d, body, ReferenceFrame::Local, Jl);
    body_jacobian(m, d, body, ReferenceFrame::World, Jw);
    body_jacobian(m, d, body, ReferenceFrame::LocalWorldAligned, Ja);
    for (int k = 0; k < m.nv; ++k) {
      const VectorX e = VectorX::Unit(m.nv, k) * eps;
      forward_kinematics(m, dp, integrate(m, q, e));
      forward_kinematics(m, dm, integrate(m, q, -e));
      const SE3& M0 = d.oMi[body];
      const SE3 &Mp = dp.oMi[body], &Mm = dm.oMi[body];
      const Vector3 dpoint = (Mp.act_point(point) - Mm.act_point(point)) / (2 * eps);
      const Motion local = (log6(M0.inverse() * Mp) - log6(M0.inverse() * Mm)) / (2 * eps);
      const Motion world = (log6(Mp * M0.inverse()) - log6(Mm * M0.inverse())) / (2 * eps);
      Motion aligned;
      aligned.head<3>() = (Mp.t - Mm.t) / (2 * eps);
      aligned.tail<3>() = (log3(Mp.R * M0.R.transpose()) - log3(Mm.R * M0.R.transpose())) / (2 * eps);
      const std::string where = m.bodies[body].name + ", column " + std::to_string(k);
      EXPECT_LT((Jp.col(k) - dpoint).cwiseAbs().maxCoeff(), 1e-6) << where;
      EXPECT_LT((Jl.col(k) - local).cwiseAbs().maxCoeff(), 1e-6) << where;
      EXPECT_LT((Jw.col(k) - world).cwiseAbs().maxCoeff(), 1e-6) << where;
      EXPECT_LT((Ja.col(k) - aligned).cwiseAbs().maxCoeff(), 1e-6) << where;
    }
  }
}

// The analytical derivatives of RNEA and ABA against central differences, the
// q-direction on the manifold (q (+) eps e_k), with external forces on every body.
TEST_P(Trees, DynamicsDerivativesMatchCentralDifferences) {
  const Model m = every_joint_tree(GetParam());
  Data d(m), dfd(m);
  Rng rng;
  const VectorX q = random_configuration(m, rng), v = rng.vector(m.nv), a = rng.vector(m.nv);
  const VectorX tau = rng.vector(m.nv);
  std::vector<Force> fext(m.nbodies());
  for (auto& f : fext) f = Force(rng.vector(6));
  rnea_derivatives(m, d, q, v, a, &fext);
  const MatrixX dtau_dq = d.dtau_dq, dtau_dv = d.dtau_dv, M = d.M;
  EXPECT_LT(max_abs(d.tau - rnea(m, dfd, q, v, a, &fext)), 1e-12 * (1 + max_abs(d.tau)));
  EXPECT_LT(max_abs(M - crba(m, dfd, q)), 1e-12 * (1 + max_abs(M)));
  aba_derivatives(m, d, q, v, tau, &fext);
  const double eps = 1e-6;
  for (int k = 0; k < m.nv; ++k) {
    const VectorX e = VectorX::Unit(m.nv, k) * eps;
    // Central differences of f(+e) and f(-e); the algorithms return references into dfd, so
    // each side is copied before the other is computed.
    const auto central = [&](auto f) {
      const VectorX plus = f(e);
      return VectorX((plus - f(VectorX(-e))) / (2 * eps));
    };
    const std::string col = "column " + std::to_string(k);
    const VectorX tq = central([&](const VectorX& x) { return rnea(m, dfd, integrate(m, q, x), v, a, &fext); });
    const VectorX tv = central([&](const VectorX& x) { return rnea(m, dfd, q, v + x, a, &fext); });
    EXPECT_LT(max_abs(dtau_dq.col(k) - tq), 1e-6 * (1 + max_abs(tq))) << col;
    EXPECT_LT(max_abs(dtau_dv.col(k) - tv), 1e-6 * (1 + max_abs(tv))) << col;
    const VectorX aq = central([&](const VectorX& x) { return aba(m, dfd, integrate(m, q, x), v, tau, &fext); });
    const VectorX av = central([&](const VectorX& x) { return aba(m, dfd, q, v + x, tau, &fext); });
    const VectorX at = central([&](const VectorX& x) { return aba(m, dfd, q, v, tau + x, &fext); });
    EXPECT_LT(max_abs(d.ddq_dq.col(k) - aq), 1e-6 * (1 + max_abs(aq))) << col;
    EXPECT_LT(max_abs(d.ddq_dv.col(k) - av), 1e-6 * (1 + max_abs(av))) << col;
    EXPECT_LT(max_abs(d.Minv.col(k) - at), 1e-6 * (1 + max_abs(at))) << col;
  }
}

TEST_P(Trees, IntegrateDifferenceRoundTrip) {
  const Model m = every_joint_tree(GetParam());
  Rng rng;
  for (int k = 0; k < 10; ++k) {
    const VectorX q0 = random_configuration(m, rng), q1 = random_configuration(m, rng);
    const VectorX v = 0.5 * rng.vector(m.nv);  // rotations well below pi
    EXPECT_LT(max_abs(difference(m, q0, integrate(m, q0, v)) - v), 1e-10);
    const VectorX q1b = integrate(m, q0, difference(m, q0, q1));
    EXPECT_LT(max_abs(difference(m, q1, q1b)), 1e-10);  // same point (a quaternion may flip sign)
    EXPECT_NO_THROW(check_configuration(m, q1b));
  }
}

INSTANTIATE_TEST_SUITE_P(Roots, Trees,
                         ::testing::Values(JointType::FreeFlyer, JointType::Revolute, JointType::Spherical),
                         [](const auto& info) { return std::string(joint_type_name(info.param)); });

TEST(Spatial, InertiaTransformsAgreeWithTheirMatrices) {
  Rng rng;
  const SE3 X(exp3(rng.vec3()), rng.vec3());
  const Inertia I1 = inertia(rng, 1.5), I2 = inertia(rng, 0.7);
  const Matrix6 B = X.inverse().action();  // parent-frame motion to child frame
  const Matrix6 Y = I1.matrix() + 0.3 * Matrix6::Identity();  // symmetric, not a rigid body's
  EXPECT_LT(max_abs(X.act_inertia(Y) - B.transpose() * Y * B), 1e-12);
  EXPECT_LT(max_abs(I1.transformed(X).matrix() - B.transpose() * I1.matrix() * B), 1e-12);
  Inertia sum = I1;
  sum += I2;
  EXPECT_LT(max_abs(sum.matrix() - I1.matrix() - I2.matrix()), 1e-12);
}

TEST(ModelChecks, BadBodiesThrowNamingTheBody) {
  Rng rng;
  const auto add = [&](const std::string& name, const std::string& parent, const Inertia& I,
                       const Vector3& axis = Vector3::UnitX()) {
    ModelBuilder b;
    b.add_body("root", "world", JointType::FreeFlyer, SE3(), inertia(rng, 1.0));
    b.add_body(name, parent, JointType::Revolute, SE3(), I, axis);
  };
  Inertia I = inertia(rng, 1.0);
  Inertia bad = I;
  bad.mass = -1.0;
  EXPECT_NE(model_error([&] { add("neg_mass", "root", bad); }).find("'neg_mass'"), std::string::npos);
  bad.mass = 0.0;
  EXPECT_NE(model_error([&] { add("zero_mass", "root", bad); }).find("'zero_mass'"), std::string::npos);
  bad = I;
  bad.I_com(0, 1) += 0.1;
  EXPECT_NE(model_error([&] { add("asym", "root", bad); }).find("'asym'"), std::string::npos);
  bad.I_com = Vector3(1.0, 1.0, -0.5).asDiagonal();
  EXPECT_NE(model_error([&] { add("not_pd", "root", bad); }).find("'not_pd'"), std::string::npos);
  bad.I_com = Vector3(0.1, 0.1, 1.0).asDiagonal();  // 0.1 + 0.1 < 1
  const std::string tri = model_error([&] { add("triangle", "root", bad); });
  EXPECT_NE(tri.find("'triangle'"), std::string::npos);
  EXPECT_NE(tri.find("triangle inequality"), std::string::npos);
  EXPECT_NE(model_error([&] { add("orphan", "nobody", I); }).find("'orphan'"), std::string::npos);
  EXPECT_NE(model_error([&] { add("no_axis", "root", I, Vector3::Zero()); }).find("'no_axis'"), std::string::npos);
  EXPECT_EQ(model_error([&] { add("good", "root", I); }), "");
}

TEST(ModelChecks, CycleThrowsNamingTheBody) {
  // A parent must exist before its child, so a cycle shows as an unknown parent.
  std::string text = serialize_model(every_joint_tree());
  const auto pos = text.find("body rev\n  parent base");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, std::string("body rev\n  parent base").size(), "body rev\n  parent pri");
  const std::string msg = model_error([&] { deserialize_model(text); });
  EXPECT_NE(msg.find("'rev'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'pri'"), std::string::npos) << msg;
}

TEST(ModelChecks, BadConfigurationThrowsNamingTheJoint) {
  const Model m = every_joint_tree();
  VectorX q = neutral(m);
  EXPECT_NE(model_error([&] { check_configuration(m, VectorX::Zero(m.nq + 1)); }).find("nq"),
            std::string::npos);
  q.segment<4>(m.joints[m.body_index("sph")].idx_q) << 0.1, 0.2, 0.3, 0.4;
  EXPECT_NE(model_error([&] { check_configuration(m, q); }).find("'sph'"), std::string::npos);
  EXPECT_NE(model_error([&] { check_velocity(m, VectorX::Zero(m.nv - 1)); }).find("nv"), std::string::npos);
}

TEST(Serialization, RoundTripIsExact) {
  const Model m = every_joint_tree();
  const std::string text = serialize_model(m);
  const Model m2 = deserialize_model(text);
  EXPECT_EQ(serialize_model(m2), text);
  ASSERT_EQ(m2.nq, m.nq);
  ASSERT_EQ(m2.nv, m.nv);
  Data d(m), d2(m2);
  Rng rng;
  const VectorX q = random_configuration(m, rng), v = rng.vector(m.nv), a = rng.vector(m.nv);
  EXPECT_EQ(max_abs(rnea(m, d, q, v, a) - rnea(m2, d2, q, v, a)), 0.0);
  EXPECT_EQ(max_abs(crba(m, d, q) - crba(m2, d2, q)), 0.0);
}

TEST(Serialization, MalformedTextThrowsWithTheLine) {
  const std::string text = serialize_model(every_joint_tree());
  EXPECT_NE(model_error([&] { deserialize_model("nonsense\n" + text); }).find("line 1"), std::string::npos);
  std::string bad = text;
  bad.replace(bad.find("  mass "), 7, "  mass x");
  EXPECT_NE(model_error([&] { deserialize_model(bad); }).find("line 11"), std::string::npos);
  EXPECT_NE(model_error([&] { deserialize_model(text.substr(0, text.size() / 2)); }).find("line"),
            std::string::npos);
  EXPECT_NE(model_error([&] { deserialize_model("alexcore-model 99\n"); }).find("version"), std::string::npos);
  EXPECT_NE(model_error([&] { read_model_file("/nonexistent/model.txt"); }).find("/nonexistent/model.txt"),
            std::string::npos);
}

}  // namespace
