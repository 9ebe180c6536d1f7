// Flight-path reconstruction: the state manifold, the Euler-angle Jacobian,
// and the filter + smoother on a synthetic constant-rate turn with known
// IMU biases and wind.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "alexcore/model.hpp"
#include "alexcore/reconstruction/flight_path.hpp"

using namespace alexcore;

TEST(Reconstruction, BoxplusBoxminusRoundTrip) {
  const StateLayout l(true);
  ASSERT_EQ(static_cast<int>(l.names().size()), l.size);
  NavigationState x;
  x.attitude = quaternion_from_euler(Vector3(0.1, -0.2, 2.5));
  x.airspeed = 9.0;
  VectorX dx = VectorX::LinSpaced(l.size, -0.3, 0.3);
  const NavigationState y = boxplus(l, x, dx);
  EXPECT_LT((boxminus(l, y, x) - dx).norm(), 1e-12);
}

TEST(Reconstruction, EulerJacobianMatchesFiniteDifferences) {
  const Vector3 e(0.3, -0.4, 1.2);
  const Quaternion q = quaternion_from_euler(e);
  EXPECT_LT((euler_from_quaternion(q) - e).norm(), 1e-12);
  const Matrix3 J = euler_rate_jacobian(e);
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i) {
    const Vector3 d = Vector3::Unit(i) * h;
    const Vector3 num = (euler_from_quaternion(q * Quaternion(exp3(d))) -
                         euler_from_quaternion(q * Quaternion(exp3(-d)))) / (2 * h);
    EXPECT_LT((num - J.col(i)).norm(), 1e-6) << "column " << i;
  }
}

// A level turn at constant airspeed in a steady wind, measured by a biased IMU.
TEST(Reconstruction, RecoversBiasesAndWindOfASyntheticTurn) {
  const int n = 3000;
  const double dt = 0.02, Va = 9.0, r = 0.15;
  const Vector3 gyro_bias(0.01, -0.01, 0.005), accel_bias(0.1, -0.15, 0.2), g(0, 0, 9.81);
  const Vector2 wind(1.0, 3.0);
  std::mt19937 gen(3);
  std::normal_distribution<double> N(0.0, 1.0);
  FlightMeasurements z;
  z.dt = dt;
  for (MatrixX* m : {&z.gyro, &z.accel, &z.attitude, &z.position, &z.velocity}) m->resize(n, 3);
  Vector3 p = Vector3::Zero();
  for (int k = 0; k < n; ++k) {
    const double psi = r * k * dt;
    // Coordinated turn: bank so that the specific force stays along capsule z.
    const double phi = std::atan(Va * r / 9.81);
    const Vector3 v(Va * std::cos(psi) + wind(0), Va * std::sin(psi) + wind(1), 4.5);
    const Vector3 a(-Va * r * std::sin(psi), Va * r * std::cos(psi), 0.0);
    const Matrix3 R = quaternion_from_euler(Vector3(phi, 0, psi)).toRotationMatrix();
    const Vector3 w = R.transpose() * Vector3(0, 0, r);
    const Vector3 f = R.transpose() * (a - g);
    for (int i = 0; i < 3; ++i) {
      z.gyro(k, i) = w(i) + gyro_bias(i) + 0.005 * N(gen);
      z.accel(k, i) = f(i) + accel_bias(i) + 0.05 * N(gen);
      z.position(k, i) = p(i) + 0.5 * N(gen);
      z.velocity(k, i) = v(i) + 0.1 * N(gen);
    }
    z.attitude.row(k) = (Vector3(phi, 0, std::remainder(psi, 2 * M_PI)) + 0.005 * Vector3(N(gen), N(gen), 2 * N(gen))).transpose();
    p += v * dt + 0.5 * a * dt * dt;
  }
  z.position(100, 0) = NAN;  // a missing sample is skipped
  const FlightPathReconstruction out = reconstruct_flight_path(z, ReconstructionOptions());
  const StateLayout l(false);
  const int mid = n / 2;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(out.state(mid, l.gyro_bias + i), gyro_bias(i), 3 * out.state_std(mid, l.gyro_bias + i) + 1e-4);
    EXPECT_NEAR(out.state(mid, l.accel_bias + i), accel_bias(i), 3 * out.state_std(mid, l.accel_bias + i) + 5e-3);
  }
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(out.state(mid, l.wind + i), wind(i), 0.2);
  EXPECT_NEAR(out.state(mid, l.airspeed), Va, 0.2);
  EXPECT_TRUE(std::isnan(out.innovation(100, 0)));
  EXPECT_TRUE(std::isfinite(out.innovation(101, 0)));
}

TEST(Reconstruction, RejectsInconsistentInput) {
  FlightMeasurements z;
  z.gyro = z.accel = z.attitude = z.position = z.velocity = MatrixX::Zero(10, 3);
  z.velocity = MatrixX::Zero(9, 3);
  EXPECT_THROW(reconstruct_flight_path(z, ReconstructionOptions()), ModelError);
  z.velocity = MatrixX::Zero(10, 3);
  z.dt = -1.0;
  EXPECT_THROW(reconstruct_flight_path(z, ReconstructionOptions()), ModelError);
}
