#include <nanobind/eigen/dense.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "alexcore/flight_filter_simulator.hpp"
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
  nb::class_<FlightFilterSimulator, OutputSimulator>(m, "FlightFilterSimulator",
      "One flight record for the filter-error fit: an extended Kalman filter whose prediction is the DAE. "
      "simulate(theta) gives the negated whitened innovations (compare with zero measurements).")
      .def("__init__", [](FlightFilterSimulator* self, const FlightOutputSimulator& record, std::vector<int> starts,
                          std::vector<MatrixX> Phi, std::vector<MatrixX> Q, std::vector<MatrixX> C,
                          std::vector<MatrixX> N, const MatrixX& P0, const VectorX& R, const MatrixX& basis,
                          const MatrixX& H, std::vector<int> gust_inputs, int vn, int ve, const VectorX& psi,
                          const MatrixX& measured) {
        GustFilterModel g{{std::move(starts), std::move(Phi), std::move(Q), std::move(C)}, std::move(N), P0, R, basis,
                          H, std::move(gust_inputs), vn, ve, psi};
        new (self) FlightFilterSimulator(record.setup(), std::move(g), measured);
      }, "record"_a, "starts"_a, "Phi"_a, "Q"_a, "C"_a, "N"_a, "P0"_a, "R"_a, "basis"_a, "H"_a, "gust_inputs"_a,
         "vn"_a, "ve"_a, "psi"_a, "measured"_a)
      .def("run", [](const FlightFilterSimulator& f, const VectorX& theta) {
        FlightFilterSimulator::Pass p;
        {
          nb::gil_scoped_release release;
          p = f.run(theta);
        }
        nb::dict d;
        d["predicted"] = std::move(p.predicted);
        d["innovations"] = std::move(p.innovations);
        d["whitened"] = std::move(p.whitened);
        d["neg_log_likelihood"] = p.neg_log_likelihood;
        d["steps"] = p.steps;
        return d;
      }, "theta"_a, "One filter pass: predictions y_k|k-1, innovations, whitened innovations, "
                    "negative log-likelihood (without the 2 pi term), IDAS steps.");
}
