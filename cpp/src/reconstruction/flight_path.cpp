#include "alexcore/reconstruction/flight_path.hpp"

#include "alexcore/reconstruction/rts.hpp"

namespace alexcore {

FlightPathReconstruction reconstruct_flight_path(const FlightMeasurements& z, const ReconstructionOptions& options) {
  const FilterPass pass = run_ekf(z, options);
  const SmoothedTrajectory s = rts_smooth(pass);
  const StateLayout& l = pass.layout;
  const int n = z.size();

  FlightPathReconstruction out;
  out.state_names = l.names();
  out.innovation_names = innovation_names();
  out.innovation = pass.innovation;
  out.innovation_std = pass.innovation_std;
  out.rejected = pass.rejected;
  out.middle_cov = s.cov[n / 2];
  out.state.resize(n, l.size);
  out.state_std.resize(n, l.size);
  out.gyro.resize(n, 3);
  out.accel.resize(n, 3);
  for (int k = 0; k < n; ++k) {
    const NavigationState& x = s.state[k];
    // The state as a vector of the error-state's layout: x (-) 0 with attitude as Euler angles.
    VectorX v = boxminus(l, x, NavigationState());
    const Vector3 euler = euler_from_quaternion(x.attitude);
    v.segment<3>(l.attitude) = euler;
    out.state.row(k) = v.transpose();
    VectorX var = s.cov[k].diagonal();
    const Matrix3 J = euler_rate_jacobian(euler);
    var.segment<3>(l.attitude) = (J * s.cov[k].block<3, 3>(l.attitude, l.attitude) * J.transpose()).diagonal();
    out.state_std.row(k) = var.cwiseMax(0.0).cwiseSqrt().transpose();
    // Invert the sensor model measured = (1 + scale) * true + bias.
    out.gyro.row(k) = ((z.gyro.row(k).transpose() - x.gyro_bias).cwiseQuotient(Vector3::Ones() + x.gyro_scale)).transpose();
    out.accel.row(k) =
        ((z.accel.row(k).transpose() - x.accel_bias).cwiseQuotient(Vector3::Ones() + x.accel_scale)).transpose();
  }
  return out;
}

}  // namespace alexcore
