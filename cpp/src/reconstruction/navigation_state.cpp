#include "alexcore/reconstruction/navigation_state.hpp"

#include <algorithm>
#include <cmath>

namespace alexcore {

StateLayout::StateLayout(bool scale_factors) {
  int n = 15;
  if (scale_factors) {
    gyro_scale = n;
    accel_scale = n + 3;
    n += 6;
  }
  wind = n;
  airspeed = n + 2;
  heading_offset = n + 3;
  size = n + 4;
}

std::vector<std::string> StateLayout::names() const {
  std::vector<std::string> n = {"x_n", "y_e", "z_d", "vn", "ve", "vd", "phi", "theta", "psi",
                                "bias_p", "bias_q", "bias_r", "bias_ax", "bias_ay", "bias_az"};
  if (gyro_scale >= 0)
    for (const char* s : {"scale_p", "scale_q", "scale_r", "scale_ax", "scale_ay", "scale_az"}) n.push_back(s);
  for (const char* s : {"wind_n", "wind_e", "airspeed", "heading_offset"}) n.push_back(s);
  return n;
}

NavigationState boxplus(const StateLayout& l, const NavigationState& x, const VectorX& dx) {
  NavigationState y = x;
  y.position += dx.segment<3>(l.position);
  y.velocity += dx.segment<3>(l.velocity);
  y.attitude = (x.attitude * Quaternion(exp3(dx.segment<3>(l.attitude)))).normalized();
  y.gyro_bias += dx.segment<3>(l.gyro_bias);
  y.accel_bias += dx.segment<3>(l.accel_bias);
  if (l.gyro_scale >= 0) {
    y.gyro_scale += dx.segment<3>(l.gyro_scale);
    y.accel_scale += dx.segment<3>(l.accel_scale);
  }
  y.wind += dx.segment<2>(l.wind);
  y.airspeed += dx(l.airspeed);
  y.heading_offset += dx(l.heading_offset);
  return y;
}

VectorX boxminus(const StateLayout& l, const NavigationState& a, const NavigationState& b) {
  VectorX d(l.size);
  d.segment<3>(l.position) = a.position - b.position;
  d.segment<3>(l.velocity) = a.velocity - b.velocity;
  d.segment<3>(l.attitude) = log3((b.attitude.conjugate() * a.attitude).toRotationMatrix());
  d.segment<3>(l.gyro_bias) = a.gyro_bias - b.gyro_bias;
  d.segment<3>(l.accel_bias) = a.accel_bias - b.accel_bias;
  if (l.gyro_scale >= 0) {
    d.segment<3>(l.gyro_scale) = a.gyro_scale - b.gyro_scale;
    d.segment<3>(l.accel_scale) = a.accel_scale - b.accel_scale;
  }
  d.segment<2>(l.wind) = a.wind - b.wind;
  d(l.airspeed) = a.airspeed - b.airspeed;
  d(l.heading_offset) = a.heading_offset - b.heading_offset;
  return d;
}

Vector3 euler_from_quaternion(const Quaternion& q) {
  const Matrix3 R = q.toRotationMatrix();
  return Vector3(std::atan2(R(2, 1), R(2, 2)), -std::asin(std::clamp(R(2, 0), -1.0, 1.0)),
                 std::atan2(R(1, 0), R(0, 0)));
}

Quaternion quaternion_from_euler(const Vector3& e) {
  return Quaternion(Eigen::AngleAxisd(e(2), Vector3::UnitZ()) * Eigen::AngleAxisd(e(1), Vector3::UnitY()) *
                    Eigen::AngleAxisd(e(0), Vector3::UnitX()));
}

Matrix3 euler_rate_jacobian(const Vector3& e) {
  const double sp = std::sin(e(0)), cp = std::cos(e(0)), tt = std::tan(e(1)), ct = std::cos(e(1));
  Matrix3 J;
  J << 1.0, sp * tt, cp * tt,  //
      0.0, cp, -sp,            //
      0.0, sp / ct, cp / ct;
  return J;
}

std::vector<std::string> innovation_names() {
  return {"x_n", "y_e", "z_d", "vn", "ve", "vd", "phi", "theta", "psi", "air_n", "air_e"};
}

}  // namespace alexcore
