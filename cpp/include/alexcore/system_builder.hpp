// Adds loop constraints, force elements and the actuator stage to a System,
// checking every field against the system (bodies, inputs and parameters
// exist, lengths are positive, ...): the path by which model files and Python
// build a System. Each element kind's fields are listed once
// (element_kinds()); the builder, the system text (which reads each force
// element through them and checks it as the builder does) and the Python
// loader all read that table.
#pragma once

#include <map>
#include <variant>

#include "alexcore/system.hpp"

namespace alexcore {

// What a field holds.
enum class FieldType {
  Body,         // a body's index
  BodyOrWorld,  // a body's index, or -1: the world
  Vector,       // 3 numbers in the body's frame (a point or a direction)
  Rotation,     // a 3x3 rotation matrix
  Number,       // a constant
  Dof,          // one of a joint's velocity coordinates
  Param,        // a number or the name of a parameter
  Input,        // an input channel's name
  Gusts,        // three input channels' names (u, v, w), or none
  Flag,         // true or false
  Numbers,      // a list of numbers
};
const char* field_type_name(FieldType type);

// A field's value as a caller gives it (the Python loader's dict values).
using FieldValue = std::variant<bool, int, double, std::string, VectorX, MatrixX, std::vector<std::string>>;
using ElementFields = std::map<std::string, FieldValue>;

struct ElementField {
  std::string name;
  FieldType type;
  bool required;
  FieldValue default_value;  // when not given (a Param's string: the parameter of that name)
  std::string line;          // the system-text line that holds it (forces only)
};

struct ElementKind {
  std::string name;
  bool is_force;  // else a constraint
  std::vector<ElementField> fields;  // in the order of the system text
};

// Every constraint and force element kind with its fields.
const std::vector<ElementKind>& element_kinds();

class SystemBuilder {
 public:
  explicit SystemBuilder(System& system) : sys_(system) {}
  // A constraint or force element of a kind in element_kinds(); fields not
  // given take their defaults. ModelError names the element and the field.
  void add(const std::string& kind, const std::string& name, const ElementFields& fields);
  // g(q) = 0 of `rows` rows with its velocity Jacobian G (rows x nv).
  void add_user_constraint(const std::string& name, int rows, std::function<VectorX(const VectorX&)> g,
                           std::function<MatrixX(const VectorX&)> G);
  void add_user_force(const std::string& name, decltype(UserForce::law) law);
  // The actuator stage on the named channels; tau ... k_line numbers or parameter names.
  void set_actuator(const std::vector<std::string>& channels, bool lag, bool play, const FieldValue& tau,
                    const FieldValue& delay, const FieldValue& friction, const FieldValue& k_line);

 private:
  System& sys_;
};

}  // namespace alexcore
