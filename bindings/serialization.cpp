#include <new>

#include <nanobind/stl/string.h>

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
  // Pickle support (models travel to Dask workers this way).
  const nb::handle cls = nb::type<Model>();
  nb::cpp_function_def([](const Model& mo) { return serialize_model(mo); }, nb::scope(cls),
                       nb::name("__getstate__"), nb::is_method());
  nb::cpp_function_def([](Model& mo, const std::string& text) { new (&mo) Model(deserialize_model(text)); },
                       nb::scope(cls), nb::name("__setstate__"), nb::is_method());
}
