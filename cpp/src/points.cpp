#include "alexcore/algorithms.hpp"

namespace alexcore {

Vector3 point_position(const Data& data, int body, const Vector3& point) {
  return data.oMi[body].act_point(point);
}

Vector3 point_velocity(const Data& data, int body, const Vector3& point) {
  const Motion& v = data.v[body];
  return data.oMi[body].R * (v.head<3>() + v.tail<3>().cross(point));
}

Vector3 point_acceleration(const Data& data, int body, const Vector3& point) {
  const Motion& v = data.v[body];
  const Motion& a = data.a[body];
  const Vector3 w = v.tail<3>();
  return data.oMi[body].R *
         (a.head<3>() + a.tail<3>().cross(point) + w.cross(v.head<3>() + w.cross(point)));
}

}  // namespace alexcore
