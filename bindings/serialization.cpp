#include <new>

#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "alexcore/serialization.hpp"
#include "bindings.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace alexcore;

void bind_serialization(nb::module_& m) {
  m.def("serialize_model", &serialize_model, "model"_a,
        "The model as versioned plain text (full double precision).");
  m.def("deserialize_model", &deserialize_model, "text"_a,
        "A model from serialize_model's text; ModelError names the line of bad input.");
  m.def("read_model_file", &read_model_file, "path"_a, "deserialize_model of a file's text.");
  m.def("serialize_system", &serialize_system, "system"_a,
        "The system as versioned plain text; ModelError names a user-defined (Python) element, which cannot be written.");
  m.def("deserialize_system", &deserialize_system, "text"_a,
        "A system from serialize_system's text; ModelError names the line and element of bad input.");
  m.def("number_fields", &number_fields, "values"_a,
        "Each value as the shortest text that reads back to it, a NaN as '' (the records' CSV cells).");
  m.def("read_system_file", &read_system_file, "path"_a, "deserialize_system of a file's text.");
  // Pickle support (models and systems travel to Dask workers this way).
  const nb::handle model = nb::type<Model>();
  nb::cpp_function_def([](const Model& mo) { return serialize_model(mo); }, nb::scope(model),
                       nb::name("__getstate__"), nb::is_method());
  nb::cpp_function_def([](Model& mo, const std::string& text) { new (&mo) Model(deserialize_model(text)); },
                       nb::scope(model), nb::name("__setstate__"), nb::is_method());
  const nb::handle system = nb::type<System>();
  nb::cpp_function_def([](const System& s) { return serialize_system(s); }, nb::scope(system),
                       nb::name("__getstate__"), nb::is_method());
  nb::cpp_function_def([](System& s, const std::string& text) { new (&s) System(deserialize_system(text)); },
                       nb::scope(system), nb::name("__setstate__"), nb::is_method());
}
