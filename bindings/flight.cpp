#include <nanobind/eigen/dense.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "alexcore/flight_output_simulator.hpp"
#include "bindings.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace alexcore;

void bind_flight(nb::module_& m) {
  m.def("sensor_parameter_names", &sensor_parameter_names,
        "Names of the measurement-side parameters a flight fit may add (effect.param).");
  nb::class_<FlightOutputSimulator, OutputSimulator>(m, "FlightOutputSimulator",
      "One flight record for the estimator: theta -> trim -> DAE along the record's inputs -> sensor channels.")
      .def("__init__", [](FlightOutputSimulator* self, const System& system, const VectorX& parameters,
                          std::vector<int> fitted, const InputTable& inputs, const VectorX& q0, const VectorX& v0,
                          bool retrim, const VectorX& t_out, const SensorConfig& sensors, std::vector<int> channels,
                          const SimulationOptions& options, const std::vector<std::string>& sensor_parameters,
                          bool idas_sensitivities, int sensitivity_threads) {
        std::vector<SensorParameter> ids;
        for (const auto& n : sensor_parameters) ids.push_back(sensor_parameter_from_name(n));
        FlightRecordSetup s{std::make_shared<const System>(system), parameters, std::move(fitted), inputs,
                            State{q0, v0, VectorX()}, retrim, t_out, sensors, std::move(channels), options, ids,
                            idas_sensitivities, sensitivity_threads};
        new (self) FlightOutputSimulator(std::move(s));
      }, "system"_a, "parameters"_a, "fitted"_a, "inputs"_a, "q0"_a, "v0"_a, "retrim"_a, "t_out"_a, "sensors"_a,
         "channels"_a, "options"_a, "sensor_parameters"_a = std::vector<std::string>(),
         "idas_sensitivities"_a = false, "sensitivity_threads"_a = 1)
      .def("trajectory", &FlightOutputSimulator::last_trajectory, nb::rv_policy::copy,
           "The trajectory of the last simulate (a copy: the next simulate overwrites it).");
}
