// A Model as plain text: versioned, human-readable, full double precision.
// Used to pickle models (to send them to Dask workers) and to hand the ALEX
// tree to the C++ benchmark. The format is described in docs/multibody.md.
#pragma once

#include <string>
#include <vector>

#include "alexcore/model.hpp"
#include "alexcore/system.hpp"

namespace alexcore {

std::string serialize_model(const Model& model);

// Shared by the text formats: the shortest text that reads back to the same
// double, and a file's whole text (ModelError names the file; what: "model", ...).
std::string number(double x);
// number() of each value, a NaN as the empty field: the flight records' CSV
// cells (Python's repr of a float costs 20 times as much).
std::vector<std::string> number_fields(const Eigen::Ref<const VectorX>& values);
std::string read_text_file(const std::string& path, const std::string& what);
// Rebuilds the model through ModelBuilder, so every body is checked again;
// throws ModelError naming the line of malformed input.
Model deserialize_model(const std::string& text);
// deserialize_model of a file's contents; ModelError names the file.
Model read_model_file(const std::string& path);

// A System likewise: the model's text, then parameters, inputs, constraints,
// force elements and actuator (docs/multibody.md). User-defined constraints
// and forces (Python callables) cannot be written: ModelError names them.
std::string serialize_system(const System& system);
System deserialize_system(const std::string& text);
System read_system_file(const std::string& path);

}  // namespace alexcore
