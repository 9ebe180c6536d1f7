#include "alexcore/turbulence.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include <Eigen/Cholesky>

#include "alexcore/model.hpp"

namespace alexcore {

namespace {

constexpr double kFoot = 0.3048;
constexpr double kTwoPi = 6.283185307179586;

// Standard normal numbers from the engine's raw bits: the same on every platform
// (up to the last bit of log, sin and cos).
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : engine_(seed) {}
  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    // u1 in (0, 1], u2 in [0, 1), 53 random bits each.
    const double u1 = (static_cast<double>(engine_() >> 11) + 1.0) * 0x1.0p-53;
    const double u2 = static_cast<double>(engine_() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1)), a = kTwoPi * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// One gust component as the exact discretisation of its shaping filter, a linear
// system x' = A x + b w, y = c x with a (double) pole at -1/T:
// x_{k+1} = Phi x_k + e_k, e_k ~ N(0, P - Phi P Phi^T), P the stationary covariance.
struct ShapingFilter {
  Eigen::Matrix2d Phi, L_step, L_stationary;
  Eigen::Vector2d c;
  int n;  // 1: first-order (u), 2: (1 + sqrt(3) T s) / (1 + T s)^2 (v, w)

  ShapingFilter(int order, double sigma, double T, double dt) : n(order) {
    Phi.setZero();
    L_step.setZero();
    L_stationary.setZero();
    c.setZero();
    if (sigma == 0.0) return;
    const double a = std::exp(-dt / T);
    Eigen::Matrix2d P = Eigen::Matrix2d::Zero();
    if (n == 1) {
      // y' = -y / T + b w: Phi = exp(-dt / T), P = sigma^2.
      Phi(0, 0) = a;
      P(0, 0) = sigma * sigma;
      c(0) = 1.0;
    } else {
      // Controllable form of 1 / (1 + T s)^2: x1' = x2, x2' = -(x1 + 2 T x2) / T^2 + w,
      // y = (x1 + sqrt(3) T x2) / T^2 * g. Stationary covariance for unit white noise:
      // P = diag(T^3 / 4, T / 4) (the Lyapunov equation of this A); g sets var y = sigma^2.
      Eigen::Matrix2d A;
      A << 0.0, 1.0, -1.0 / (T * T), -2.0 / T;
      Phi = a * (Eigen::Matrix2d::Identity() + (A + Eigen::Matrix2d::Identity() / T) * dt);
      P = Eigen::Vector2d(T * T * T / 4.0, T / 4.0).asDiagonal();
      c << 1.0 / (T * T), std::sqrt(3.0) / T;
      c *= sigma / std::sqrt(c.dot(P * c));
    }
    L_stationary.topLeftCorner(n, n) = P.topLeftCorner(n, n).llt().matrixL();
    const Eigen::Matrix2d Q = P - Phi * P * Phi.transpose();
    // Q is positive definite for dt > 0; LDLT survives the round-off of a very small dt.
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(Q.topLeftCorner(n, n));
    const Eigen::VectorXd d = ldlt.vectorD().cwiseMax(0.0).cwiseSqrt();
    Eigen::MatrixXd L = ldlt.transpositionsP().transpose() * Eigen::MatrixXd(ldlt.matrixL()) * d.asDiagonal();
    L_step.topLeftCorner(n, n) = L;
  }

  Eigen::Vector2d draw(const Eigen::Matrix2d& L, Gaussian& g) const {
    Eigen::Vector2d z = Eigen::Vector2d::Zero();
    for (int i = 0; i < n; ++i) z(i) = g();
    return L * z;
  }
};

}  // namespace

DrydenScales dryden_scales(double w20_ms, double altitude_m) {
  if (!std::isfinite(w20_ms) || w20_ms < 0.0)
    throw ModelError("turbulence: w20_ms must be finite and >= 0, got " + std::to_string(w20_ms));
  if (!std::isfinite(altitude_m))
    throw ModelError("turbulence: altitude_m must be finite");
  const double h = std::clamp(altitude_m / kFoot, 10.0, 1000.0);  // ft
  const double f = 0.177 + 0.000823 * h;
  DrydenScales s;
  const double sigma_w = 0.1 * w20_ms;  // the ratio holds in any unit
  s.sigma = Vector3(sigma_w / std::pow(f, 0.4), sigma_w / std::pow(f, 0.4), sigma_w);
  s.length = Vector3(h / std::pow(f, 1.2), h / std::pow(f, 1.2), h) * kFoot;
  return s;
}

MatrixX turbulence_series(double w20_ms, double altitude_m, double airspeed_ms, double dt, double duration,
                          std::uint64_t seed) {
  const DrydenScales s = dryden_scales(w20_ms, altitude_m);
  if (!std::isfinite(airspeed_ms) || airspeed_ms <= 0.0)
    throw ModelError("turbulence: airspeed_ms must be finite and > 0, got " + std::to_string(airspeed_ms));
  if (!std::isfinite(dt) || dt <= 0.0) throw ModelError("turbulence: dt must be finite and > 0");
  if (!std::isfinite(duration) || duration < 0.0) throw ModelError("turbulence: duration must be finite and >= 0");
  const double steps = std::floor(duration / dt * (1.0 + 1e-12));
  if (steps > 1e9) throw ModelError("turbulence: duration / dt gives more than 1e9 samples");
  const Eigen::Index n = static_cast<Eigen::Index>(steps) + 1;
  const ShapingFilter filters[3] = {ShapingFilter(1, s.sigma(0), s.length(0) / airspeed_ms, dt),
                                    ShapingFilter(2, s.sigma(1), s.length(1) / airspeed_ms, dt),
                                    ShapingFilter(2, s.sigma(2), s.length(2) / airspeed_ms, dt)};
  Gaussian g(seed);
  Eigen::Vector2d x[3];
  for (int j = 0; j < 3; ++j) x[j] = filters[j].draw(filters[j].L_stationary, g);
  MatrixX out(n, 3);
  for (Eigen::Index k = 0; k < n; ++k) {
    for (int j = 0; j < 3; ++j) {
      if (k > 0) x[j] = filters[j].Phi * x[j] + filters[j].draw(filters[j].L_step, g);
      out(k, j) = filters[j].c.dot(x[j]);
    }
  }
  return out;
}

}  // namespace alexcore
