#include "alexcore/reconstruction/ekf.hpp"
#include "alexcore/interrupt.hpp"

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "alexcore/model.hpp"

namespace alexcore {

namespace {

constexpr double kPi = 3.14159265358979323846;

double wrap_angle(double a) { return std::remainder(a, 2.0 * kPi); }

bool finite_row(const MatrixX& m, int k) { return m.row(k).allFinite(); }

void check_channel(const MatrixX& m, int n, const char* name) {
  if (m.rows() != n || m.cols() != 3)
    throw ModelError(std::string("flight-path reconstruction: ") + name + " must be N x 3 with N = " +
                     std::to_string(n) + " rows (got " + std::to_string(m.rows()) + " x " +
                     std::to_string(m.cols()) + ")");
}

// The first complete sample of a channel: the filter starts from it.
Vector3 first_sample(const MatrixX& m, const char* name) {
  for (int k = 0; k < m.rows(); ++k)
    if (finite_row(m, k)) return m.row(k).transpose();
  throw ModelError(std::string("flight-path reconstruction: channel ") + name + " has no complete sample");
}

// The IMU over one step: the mean of the two ends' samples where both exist,
// otherwise whichever exists, otherwise the last one used (zero-order hold).
Vector3 step_input(const MatrixX& m, int k, Vector3& held) {
  const bool a = finite_row(m, k - 1), b = finite_row(m, k);
  if (a && b) held = 0.5 * (m.row(k - 1) + m.row(k)).transpose();
  else if (a) held = m.row(k - 1).transpose();
  else if (b) held = m.row(k).transpose();
  return held;
}

// Noises and priors must be positive sigmas and walks non-negative, or the
// covariances stop being covariances.
void check_options(const ReconstructionOptions& o) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw ModelError(std::string("flight-path reconstruction: option ") + name + " must be positive and finite, got " +
                       std::to_string(v));
  };
  auto non_negative = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v))
      throw ModelError(std::string("flight-path reconstruction: option ") + name + " must be >= 0 and finite, got " +
                       std::to_string(v));
  };
  for (int i = 0; i < 3; ++i) {
    positive(o.gyro_noise(i), "gyro_noise");
    positive(o.accel_noise(i), "accel_noise");
    positive(o.attitude_noise(i), "attitude_noise");
    positive(o.position_noise(i), "position_noise");
    positive(o.velocity_noise(i), "velocity_noise");
  }
  if (!o.gravity.allFinite()) throw ModelError("flight-path reconstruction: option gravity must be finite");
  positive(o.air_velocity_noise, "air_velocity_noise");
  positive(o.air_velocity_correlation_time, "air_velocity_correlation_time");
  non_negative(o.gyro_bias_walk, "gyro_bias_walk");
  non_negative(o.accel_bias_walk, "accel_bias_walk");
  non_negative(o.scale_walk, "scale_walk");
  non_negative(o.wind_walk, "wind_walk");
  non_negative(o.airspeed_walk, "airspeed_walk");
  non_negative(o.heading_offset_walk, "heading_offset_walk");
  positive(o.gyro_bias_prior, "gyro_bias_prior");
  positive(o.accel_bias_prior, "accel_bias_prior");
  positive(o.scale_prior, "scale_prior");
  positive(o.wind_prior, "wind_prior");
  positive(o.airspeed_prior, "airspeed_prior");
  positive(o.heading_offset_prior, "heading_offset_prior");
}

NavigationState initial_state(const FlightMeasurements& z) {
  NavigationState x;
  x.position = first_sample(z.position, "x_n y_e z_d");
  x.velocity = first_sample(z.velocity, "vn ve vd");
  x.attitude = quaternion_from_euler(first_sample(z.attitude, "phi theta psi"));
  x.airspeed = x.velocity.head<2>().norm();  // wind unknown yet: all of the ground speed
  return x;
}

MatrixX initial_covariance(const StateLayout& l, const ReconstructionOptions& o) {
  VectorX s(l.size);
  s.segment<3>(l.position) = o.position_noise;
  s.segment<3>(l.velocity) = o.velocity_noise;
  s.segment<3>(l.attitude) = o.attitude_noise;
  s.segment<3>(l.gyro_bias).setConstant(o.gyro_bias_prior);
  s.segment<3>(l.accel_bias).setConstant(o.accel_bias_prior);
  if (l.gyro_scale >= 0) s.segment<6>(l.gyro_scale).setConstant(o.scale_prior);
  s.segment<2>(l.wind).setConstant(o.wind_prior);
  s(l.airspeed) = o.airspeed_prior;
  s(l.heading_offset) = o.heading_offset_prior;
  return s.array().square().matrix().asDiagonal();
}

// Strapdown propagation of x over dt with measured rates w_m and specific force
// f_m; writes the error-state transition F and the process noise Q.
NavigationState propagate(const StateLayout& l, const ReconstructionOptions& o, const NavigationState& x,
                          const Vector3& w_m, const Vector3& f_m, double dt, MatrixX& F, MatrixX& Q) {
  const Vector3 gyro_gain = (Vector3::Ones() + x.gyro_scale).cwiseInverse();
  const Vector3 accel_gain = (Vector3::Ones() + x.accel_scale).cwiseInverse();
  const Vector3 w = (w_m - x.gyro_bias).cwiseProduct(gyro_gain);
  const Vector3 f = (f_m - x.accel_bias).cwiseProduct(accel_gain);
  const Matrix3 R = x.attitude.toRotationMatrix();
  const Vector3 a = R * f + o.gravity;

  NavigationState y = x;
  y.position += x.velocity * dt + 0.5 * a * dt * dt;
  y.velocity += a * dt;
  const Matrix3 dR = exp3(w * dt);
  y.attitude = (x.attitude * Quaternion(dR)).normalized();

  F = MatrixX::Identity(kNavigationRows, l.size);
  F.block<3, 3>(l.position, l.velocity).diagonal().setConstant(dt);
  F.block<3, 3>(l.velocity, l.attitude) = -R * skew(f) * dt;
  F.block<3, 3>(l.velocity, l.accel_bias) = -R * accel_gain.asDiagonal() * dt;
  F.block<3, 3>(l.attitude, l.attitude) = dR.transpose();
  F.block<3, 3>(l.attitude, l.gyro_bias) = -Matrix3(gyro_gain.asDiagonal()) * dt;
  if (l.gyro_scale >= 0) {
    F.block<3, 3>(l.velocity, l.accel_scale) = -R * f.cwiseProduct(accel_gain).asDiagonal() * dt;
    F.block<3, 3>(l.attitude, l.gyro_scale) = -Matrix3(w.cwiseProduct(gyro_gain).asDiagonal()) * dt;
  }

  Q.setZero(l.size, l.size);
  const Vector3 sa = o.accel_noise.cwiseProduct(accel_gain) * dt;
  Q.block<3, 3>(l.velocity, l.velocity) = R * sa.array().square().matrix().asDiagonal() * R.transpose();
  Q.block<3, 3>(l.attitude, l.attitude) =
      (o.gyro_noise.cwiseProduct(gyro_gain) * dt).array().square().matrix().asDiagonal();
  auto walk = [&](int at, int n, double sigma) {
    if (at >= 0) Q.block(at, at, n, n).diagonal().setConstant(sigma * sigma * dt);
  };
  walk(l.gyro_bias, 3, o.gyro_bias_walk);
  walk(l.accel_bias, 3, o.accel_bias_walk);
  walk(l.gyro_scale, 6, o.scale_walk);
  walk(l.wind, 2, o.wind_walk);
  walk(l.airspeed, 1, o.airspeed_walk);
  walk(l.heading_offset, 1, o.heading_offset_walk);
  return y;
}

// Innovations (measured minus predicted), their Jacobian and noise for the
// channels measured at sample k; the air channels are the flight assumption's
// pseudo-measurement 0 = v_h - V_a (cos chi, sin chi) - wind, chi = psi + offset.
struct Linearization {
  VectorX y;
  MatrixX H;
  VectorX r2;  // measurement noise variances
  Eigen::VectorXi channel;
};

Linearization linearize(const StateLayout& l, const ReconstructionOptions& o, const FlightMeasurements& z,
                        int k, const NavigationState& x) {
  Linearization lin;
  lin.y.resize(kInnovationChannels);
  lin.H.setZero(kInnovationChannels, l.size);
  lin.r2.resize(kInnovationChannels);
  lin.channel.resize(kInnovationChannels);
  int m = 0;
  auto add = [&](int channel, double y, double sigma) {
    lin.y(m) = y;
    lin.r2(m) = sigma * sigma;
    lin.channel(m) = channel;
    return m++;
  };
  for (int i = 0; i < 3; ++i) {
    if (std::isfinite(z.position(k, i)))
      lin.H(add(i, z.position(k, i) - x.position(i), o.position_noise(i)), l.position + i) = 1.0;
    if (std::isfinite(z.velocity(k, i)))
      lin.H(add(3 + i, z.velocity(k, i) - x.velocity(i), o.velocity_noise(i)), l.velocity + i) = 1.0;
  }
  const Vector3 euler = euler_from_quaternion(x.attitude);
  const Matrix3 J = euler_rate_jacobian(euler);
  for (int i = 0; i < 3; ++i)
    if (std::isfinite(z.attitude(k, i)))
      lin.H.block<1, 3>(add(6 + i, wrap_angle(z.attitude(k, i) - euler(i)), o.attitude_noise(i)), l.attitude) =
          J.row(i);

  const double chi = euler(2) + x.heading_offset;
  const Vector2 along(std::cos(chi), std::sin(chi)), across(-std::sin(chi), std::cos(chi));
  const Vector2 h = x.velocity.head<2>() - x.airspeed * along - x.wind;
  const double sigma_air = o.air_velocity_noise * std::sqrt(o.air_velocity_correlation_time / z.dt);
  for (int i = 0; i < 2; ++i) {
    const int row = add(9 + i, -h(i), sigma_air);
    lin.H(row, l.velocity + i) = 1.0;
    lin.H.block<1, 3>(row, l.attitude) = -x.airspeed * across(i) * J.row(2);
    lin.H(row, l.airspeed) = -along(i);
    lin.H(row, l.heading_offset) = -x.airspeed * across(i);
    lin.H(row, l.wind + i) = -1.0;
  }
  lin.y.conservativeResize(m);
  lin.H.conservativeResize(m, Eigen::NoChange);
  lin.r2.conservativeResize(m);
  lin.channel.conservativeResize(m);
  return lin;
}

// Drops the rows whose innovation exceeds `gate` predicted sigmas (a GPS
// glitch, say), recording them in pass.rejected; gate <= 0 keeps every row.
Linearization gate(const Linearization& lin, const MatrixX& P, double gate, FilterPass& pass, int k) {
  if (gate <= 0.0) return lin;
  std::vector<int> keep;
  for (int i = 0; i < lin.y.size(); ++i) {
    const double s2 = lin.H.row(i) * P * lin.H.row(i).transpose() + lin.r2(i);
    if (std::abs(lin.y(i)) <= gate * std::sqrt(s2)) {
      keep.push_back(i);
    } else {
      pass.rejected(k, lin.channel(i)) = 1;
      pass.innovation(k, lin.channel(i)) = lin.y(i);
      pass.innovation_std(k, lin.channel(i)) = std::sqrt(s2);
    }
  }
  if (static_cast<int>(keep.size()) == lin.y.size()) return lin;
  Linearization out;
  const int m = static_cast<int>(keep.size());
  out.y.resize(m);
  out.H.resize(m, lin.H.cols());
  out.r2.resize(m);
  out.channel.resize(m);
  for (int j = 0; j < m; ++j) {
    out.y(j) = lin.y(keep[j]);
    out.H.row(j) = lin.H.row(keep[j]);
    out.r2(j) = lin.r2(keep[j]);
    out.channel(j) = lin.channel(keep[j]);
  }
  return out;
}

}  // namespace

MatrixX apply_transition(const MatrixX& F, const MatrixX& M) {
  MatrixX FM = M;
  FM.topRows(kNavigationRows).noalias() = F * M;
  return FM;
}

FilterPass run_ekf(const FlightMeasurements& z, const ReconstructionOptions& o) {
  const int n = z.size();
  if (n < 2) throw ModelError("flight-path reconstruction: need at least 2 samples, got " + std::to_string(n));
  if (!(z.dt > 0.0) || !std::isfinite(z.dt))
    throw ModelError("flight-path reconstruction: the sample interval dt must be positive, got " +
                     std::to_string(z.dt));
  check_channel(z.gyro, n, "gyro (p q r)");
  check_channel(z.accel, n, "accel (ax ay az)");
  check_channel(z.attitude, n, "attitude (phi theta psi)");
  check_channel(z.position, n, "position (x_n y_e z_d)");
  check_channel(z.velocity, n, "velocity (vn ve vd)");
  check_options(o);

  FilterPass pass{StateLayout(o.estimate_scale_factors)};
  const StateLayout& l = pass.layout;
  pass.predicted.reserve(n);
  pass.filtered.reserve(n);
  pass.predicted_cov.reserve(n);
  pass.filtered_cov.reserve(n);
  pass.transition.reserve(n);
  pass.innovation.setConstant(n, kInnovationChannels, NAN);
  pass.innovation_std.setConstant(n, kInnovationChannels, NAN);
  pass.rejected.setZero(n, kInnovationChannels);

  NavigationState x = initial_state(z);
  MatrixX P = initial_covariance(l, o);
  MatrixX F = MatrixX::Identity(kNavigationRows, l.size), Q(l.size, l.size);
  Vector3 gyro_held = first_sample(z.gyro, "p q r"), accel_held = first_sample(z.accel, "ax ay az");
  for (int k = 0; k < n; ++k) {
    check_interrupt();
    if (k > 0) {
      x = propagate(l, o, x, step_input(z.gyro, k, gyro_held), step_input(z.accel, k, accel_held), z.dt, F, Q);
      P = apply_transition(F, apply_transition(F, P).transpose()) + Q;  // F P F^T + Q, P symmetric
    }
    pass.predicted.push_back(x);
    pass.predicted_cov.push_back(P);
    pass.transition.push_back(F);

    const Linearization lin = gate(linearize(l, o, z, k, x), P, o.innovation_gate, pass, k);
    const MatrixX PHt = P * lin.H.transpose();
    MatrixX S = lin.H * PHt;
    S.diagonal() += lin.r2;
    const Eigen::LDLT<MatrixX> S_ldlt(S);
    const MatrixX K = S_ldlt.solve(PHt.transpose()).transpose();
    x = boxplus(l, x, K * lin.y);
    P -= K * PHt.transpose();  // P - K S K^T, kept symmetric below
    P = 0.5 * (P + P.transpose()).eval();
    for (int i = 0; i < lin.y.size(); ++i) {
      pass.innovation(k, lin.channel(i)) = lin.y(i);
      pass.innovation_std(k, lin.channel(i)) = std::sqrt(S(i, i));
    }
    if (!P.diagonal().allFinite() || !x.position.allFinite() || !x.velocity.allFinite())
      throw SimulationError("flight-path reconstruction diverged at sample " + std::to_string(k) +
                            " (t = " + std::to_string(k * z.dt) + " s from the first sample)");
    pass.filtered.push_back(x);
    pass.filtered_cov.push_back(P);
  }
  return pass;
}

}  // namespace alexcore
