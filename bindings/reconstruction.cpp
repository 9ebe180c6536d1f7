#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "alexcore/reconstruction/flight_path.hpp"
#include "bindings.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace alexcore;

void bind_reconstruction(nb::module_& m) {
  using O = ReconstructionOptions;
  nb::class_<O>(m, "ReconstructionOptions",
                "Noise and prior choices of the flight-path reconstruction (1-sigma; sensor noises per "
                "sample, random walks per sqrt(s)).")
      .def(nb::init<>())
      .def_rw("estimate_scale_factors", &O::estimate_scale_factors)
      .def_rw("gravity", &O::gravity)
      .def_rw("gyro_noise", &O::gyro_noise)
      .def_rw("accel_noise", &O::accel_noise)
      .def_rw("attitude_noise", &O::attitude_noise)
      .def_rw("position_noise", &O::position_noise)
      .def_rw("velocity_noise", &O::velocity_noise)
      .def_rw("air_velocity_noise", &O::air_velocity_noise)
      .def_rw("air_velocity_correlation_time", &O::air_velocity_correlation_time)
      .def_rw("innovation_gate", &O::innovation_gate)
      .def_rw("gyro_bias_walk", &O::gyro_bias_walk)
      .def_rw("accel_bias_walk", &O::accel_bias_walk)
      .def_rw("scale_walk", &O::scale_walk)
      .def_rw("wind_walk", &O::wind_walk)
      .def_rw("airspeed_walk", &O::airspeed_walk)
      .def_rw("heading_offset_walk", &O::heading_offset_walk)
      .def_rw("gyro_bias_prior", &O::gyro_bias_prior)
      .def_rw("accel_bias_prior", &O::accel_bias_prior)
      .def_rw("scale_prior", &O::scale_prior)
      .def_rw("wind_prior", &O::wind_prior)
      .def_rw("airspeed_prior", &O::airspeed_prior)
      .def_rw("heading_offset_prior", &O::heading_offset_prior);

  using R = FlightPathReconstruction;
  nb::class_<R>(m, "FlightPathReconstruction", "Smoothed states, their sigmas, corrected IMU and innovations.")
      .def_ro("state_names", &R::state_names)
      .def_ro("state", &R::state)
      .def_ro("state_std", &R::state_std)
      .def_ro("middle_cov", &R::middle_cov)
      .def_ro("gyro", &R::gyro)
      .def_ro("accel", &R::accel)
      .def_ro("innovation_names", &R::innovation_names)
      .def_ro("innovation", &R::innovation)
      .def_ro("innovation_std", &R::innovation_std)
      .def_ro("rejected", &R::rejected);

  m.def(
      "reconstruct_flight_path",
      [](double dt, const MatrixX& gyro, const MatrixX& accel, const MatrixX& attitude, const MatrixX& position,
         const MatrixX& velocity, const O& options) {
        FlightMeasurements z{dt, gyro, accel, attitude, position, velocity};
        nb::gil_scoped_release release;
        return reconstruct_flight_path(z, options);
      },
      "dt"_a, "gyro"_a, "accel"_a, "attitude"_a, "position"_a, "velocity"_a, "options"_a,
      "EKF + RTS flight-path reconstruction from N x 3 arrays (NaN = missing sample).");
}
