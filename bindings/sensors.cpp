#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "alexcore/algorithms.hpp"
#include "alexcore/sensors.hpp"
#include "alexcore/turbulence.hpp"
#include "bindings.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace alexcore;

namespace {
Markers markers_from_rows(const MatrixX& rows) {
  if (rows.rows() != 4 || rows.cols() != 3)
    throw ModelError("markers must be a 4 x 3 array (canopy axes, from the canopy CG)");
  Markers m;
  for (int i = 0; i < 4; ++i) m[i] = rows.row(i).transpose();
  return m;
}
MatrixX markers_to_rows(const Markers& m) {
  MatrixX rows(4, 3);
  for (int i = 0; i < 4; ++i) rows.row(i) = m[i].transpose();
  return rows;
}
}  // namespace

void bind_sensors(nb::module_& m) {
  nb::class_<CameraModel>(m, "CameraModel",
                          "Pinhole-radial camera fixed to the capsule: intrinsics, k1, k2, centre `position` "
                          "(capsule axes from the capsule CG) and R (columns = camera axes in capsule axes).")
      .def(nb::init<>())
      .def_rw("width", &CameraModel::width)
      .def_rw("height", &CameraModel::height)
      .def_rw("fx", &CameraModel::fx)
      .def_rw("fy", &CameraModel::fy)
      .def_rw("cx", &CameraModel::cx)
      .def_rw("cy", &CameraModel::cy)
      .def_rw("k1", &CameraModel::k1)
      .def_rw("k2", &CameraModel::k2)
      .def_rw("position", &CameraModel::position)
      .def_rw("R", &CameraModel::R)
      .def("__eq__", [](const CameraModel& a, const CameraModel& b) { return a == b; });

  nb::class_<SensorConfig>(m, "SensorConfig", "What the sensor model needs to know (see docs/sensors.md).")
      .def(nb::init<>())
      .def_rw("capsule", &SensorConfig::capsule)
      .def_rw("canopy", &SensorConfig::canopy)
      .def_rw("canopy_cg", &SensorConfig::canopy_cg)
      .def_rw("canopy_axes", &SensorConfig::canopy_axes)
      .def_prop_rw("markers", [](const SensorConfig& c) { return markers_to_rows(c.markers); },
                   [](SensorConfig& c, const MatrixX& rows) { c.markers = markers_from_rows(rows); })
      .def_rw("camera", &SensorConfig::camera)
      .def_rw("camera_true", &SensorConfig::camera_true)
      .def_rw("gyro_bias", &SensorConfig::gyro_bias)
      .def_rw("accel_bias", &SensorConfig::accel_bias)
      .def_rw("xm_ref", &SensorConfig::xm_ref)
      .def_rw("ym_ref", &SensorConfig::ym_ref)
      .def_rw("gps_origin", &SensorConfig::gps_origin);

  m.def("sensor_channel_names", &sensor_channel_names, "The channels of a measurement vector, in order.");
  m.def("wrapped_angle_channels", &wrapped_angle_channels, "The angle channels given in (-pi, pi].");
  m.def("check_sensor_config", &check_sensor_config, "model"_a, "config"_a);
  m.def("measure", [](const Model& mo, Data& d, const SensorConfig& c, const VectorX& q, const VectorX& v,
                      const VectorX& vdot) {
    check_sensor_config(mo, c);
    check_configuration(mo, q);
    check_velocity(mo, v);
    check_velocity(mo, vdot, "vdot");
    VectorX y(kSensorChannels);
    measure(mo, d, c, q, v, vdot, y);
    return y;
  }, "model"_a, "data"_a, "config"_a, "q"_a, "v"_a, "vdot"_a, "Noise-free measurement vector (26) at one state.");
  m.def("measure_trajectory", [](const Model& mo, const SensorConfig& c, const MatrixX& q, const MatrixX& v,
                                 const MatrixX& vdot) {
    nb::gil_scoped_release release;
    return measure_trajectory(mo, c, q, v, vdot);
  }, "model"_a, "config"_a, "q"_a, "v"_a, "vdot"_a, "Noise-free measurements, N x 26, of N states.");
  m.def("camera_project", [](const CameraModel& cam, const MatrixX& points) {
    if (points.cols() != 3) throw ModelError("camera_project: points must be N x 3 (capsule axes)");
    check_camera(cam, "camera_project: camera");
    MatrixX uv(points.rows(), 2);
    for (Eigen::Index i = 0; i < points.rows(); ++i) uv.row(i) = project(cam, points.row(i).transpose()).transpose();
    return uv;
  }, "camera"_a, "points"_a, "Pixels (N x 2) of points in capsule axes; NaN behind the camera.");
  m.def("canopy_pose_from_pixels", [](const CameraModel& cam, const MatrixX& markers, const MatrixX& uv,
                                      const Matrix3& R0, const Vector3& p0, int max_iterations) {
    check_camera(cam, "canopy_pose_from_pixels: camera");
    if (uv.rows() != 4 || uv.cols() != 2) throw ModelError("canopy_pose_from_pixels: uv must be 4 x 2");
    CanopyPose start;
    start.R = R0;
    start.p = p0;
    const CanopyPose f = canopy_pose_from_pixels(cam, markers_from_rows(markers), uv, start, max_iterations);
    nb::dict d;
    d["R_rel"] = f.R;
    d["p_rel"] = f.p;
    d["reprojection_px"] = f.reprojection_px;
    d["iterations"] = f.iterations;
    d["converged"] = f.converged;
    return d;
  }, "camera"_a, "markers"_a, "uv"_a, "R0"_a, "p0"_a, "max_iterations"_a = 100,
     "Gauss-Newton PnP of the four markers from the pose (R0, p0): dict R_rel, p_rel, reprojection_px, "
     "iterations, converged.");

  m.def("dryden_scales", [](double w20, double h) {
    const DrydenScales s = dryden_scales(w20, h);
    nb::dict d;
    d["sigma"] = s.sigma;
    d["length"] = s.length;
    return d;
  }, "w20_ms"_a, "altitude_m"_a, "Dryden intensities sigma (u, v, w) [m/s] and scale lengths (m).");
  m.def("turbulence_series", [](double w20, double h, double V, double dt, double duration, std::uint64_t seed) {
    nb::gil_scoped_release release;
    return turbulence_series(w20, h, V, dt, duration, seed);
  }, "w20_ms"_a, "altitude_m"_a, "airspeed_ms"_a, "dt"_a, "duration"_a, "seed"_a,
     "Dryden gusts (u along heading, v right, w down) [m/s], N x 3 at t = k dt on [0, duration].");
}
