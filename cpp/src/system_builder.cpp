#include "alexcore/system_builder.hpp"

#include <algorithm>
#include <type_traits>

#include "element_fields.hpp"

namespace alexcore {

using namespace element_fields;

const char* field_type_name(FieldType type) {
  switch (type) {
    case FieldType::Body: return "body";
    case FieldType::BodyOrWorld: return "body_or_world";
    case FieldType::Vector: return "vector";
    case FieldType::Rotation: return "rotation";
    case FieldType::Number: return "number";
    case FieldType::Dof: return "dof";
    case FieldType::Param: return "param";
    case FieldType::Input: return "input";
    case FieldType::Gusts: return "gusts";
    case FieldType::Flag: return "flag";
    case FieldType::Numbers: return "numbers";
  }
  return "?";
}

namespace {

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// A number, or a parameter's name.
ParamRef param_ref(const Parameters& parameters, const FieldValue& v) {
  ParamRef r;
  if (const auto* name = std::get_if<std::string>(&v)) r.index = parameters.index(*name);
  else if (const auto* x = std::get_if<double>(&v)) r.value = *x;
  else if (const auto* i = std::get_if<int>(&v)) r.value = *i;
  else throw ModelError("must be a number or a parameter name");
  return r;
}

// Describes each field: its type, need, default and system-text line.
class Describe {
 public:
  explicit Describe(ElementKind& kind) : kind_(kind) {}
  void line(const char* key) { line_ = key; }
  template <class T>
  void operator()(FieldType type, const std::string& name, const T& member, Need need) {
    kind_.fields.push_back({name, type, need == Need::Required,
                            need == Need::ParameterOfItsName ? FieldValue(name) : value_of(member), line_});
  }

 private:
  template <class T>
  static FieldValue value_of(const T& m) {
    if constexpr (std::is_same_v<T, ParamRef>) return m.value;
    else if constexpr (std::is_same_v<T, Vector3> || std::is_same_v<T, VectorX>) return VectorX(m);
    else if constexpr (std::is_same_v<T, Matrix3>) return MatrixX(m);
    else if constexpr (std::is_same_v<T, std::array<int, 3>>) return std::vector<std::string>();  // none
    else return m;
  }
  ElementKind& kind_;
  std::string line_;
};

// Sets each field from the values given, checking each against the system.
class FromFields {
 public:
  FromFields(const System& sys, const std::string& who, const ElementFields& given)
      : sys_(sys), who_(who), given_(given) {}
  void line(const char*) {}
  template <class T>
  void operator()(FieldType type, const std::string& name, T& member, Need need) {
    known_.push_back(name);
    const auto it = given_.find(name);
    if (it == given_.end()) {
      if (need == Need::Required) fail(name, "is required");
      if constexpr (std::is_same_v<T, ParamRef>)
        if (need == Need::ParameterOfItsName) member = param(name, FieldValue(name));
      return;
    }
    ++used_;
    set(type, name, it->second, member);
  }
  // Every value given names a field of the kind.
  void all_used() const {
    if (used_ == given_.size()) return;
    for (const auto& [name, value] : given_)
      if (std::find(known_.begin(), known_.end(), name) == known_.end()) fail(name, "unknown field (known: " + join(known_) + ")");
  }
  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw ModelError(who_ + "." + field + ": " + what);
  }

 private:
  template <class V>
  const V& get(const std::string& name, const FieldValue& v, const char* what) const {
    if (const V* x = std::get_if<V>(&v)) return *x;
    fail(name, std::string("must be ") + what);
  }
  ParamRef param(const std::string& name, const FieldValue& v) const {
    try {
      return param_ref(sys_.parameters, v);
    } catch (const ModelError& e) {
      fail(name, e.what());
    }
  }
  int input(const std::string& name, const std::string& channel) const {
    try {
      return sys_.input_index(channel);
    } catch (const ModelError& e) {
      fail(name, e.what());
    }
  }
  void set(FieldType type, const std::string& name, const FieldValue& v, int& m) const {
    if (type == FieldType::Input) {
      m = input(name, get<std::string>(name, v, "an input channel's name"));
      return;
    }
    m = get<int>(name, v, "an integer");
    if (type == FieldType::Dof && m < 0) fail(name, "must not be negative");
    const int first = type == FieldType::BodyOrWorld ? -1 : 0;
    if ((type == FieldType::Body || type == FieldType::BodyOrWorld) && (m < first || m >= sys_.model.nbodies()))
      fail(name, "body index " + std::to_string(m) + " out of range [" + std::to_string(first) + ", " +
                     std::to_string(sys_.model.nbodies() - 1) + "]");
  }
  void set(FieldType, const std::string& name, const FieldValue& v, Vector3& m) const {
    const VectorX& x = get<VectorX>(name, v, "3 numbers");
    if (x.size() != 3) fail(name, "must be 3 numbers");
    m = x;
  }
  void set(FieldType, const std::string& name, const FieldValue& v, Matrix3& m) const {
    const MatrixX& x = get<MatrixX>(name, v, "a 3x3 matrix");
    if (x.rows() != 3 || x.cols() != 3) fail(name, "must be a 3x3 matrix");
    m = x;
  }
  void set(FieldType, const std::string& name, const FieldValue& v, double& m) const {
    m = std::holds_alternative<int>(v) ? std::get<int>(v) : get<double>(name, v, "a number");
  }
  void set(FieldType, const std::string& name, const FieldValue& v, ParamRef& m) const { m = param(name, v); }
  void set(FieldType, const std::string& name, const FieldValue& v, bool& m) const {
    m = get<bool>(name, v, "true or false");
  }
  void set(FieldType, const std::string& name, const FieldValue& v, VectorX& m) const {
    const auto* none = std::get_if<std::vector<std::string>>(&v);  // an empty list converts as one of names
    m = none && none->empty() ? VectorX() : get<VectorX>(name, v, "a list of numbers");
  }
  void set(FieldType, const std::string& name, const FieldValue& v, std::array<int, 3>& m) const {
    const auto& channels = get<std::vector<std::string>>(name, v, "a list of input channels' names");
    if (channels.empty()) return;
    if (channels.size() != 3) fail(name, "gusts need three input channels (u, v, w)");
    for (int i = 0; i < 3; ++i) m[i] = input(name, channels[i]);
  }

  const System& sys_;
  const std::string& who_;
  const ElementFields& given_;
  std::vector<std::string> known_;
  size_t used_ = 0;
};

Constraint constraint(const std::string& name, const Coincident& e, PrimitiveType type, double length = 0.0) {
  Primitive p{type};
  p.body_a = e.body_a, p.a = e.point_a, p.body_b = e.body_b, p.b = e.point_b, p.length = length;
  Constraint c;
  c.name = name;
  c.parts.push_back(p);
  return c;
}
Constraint constraint(const std::string& name, const Coincident& e) {
  return constraint(name, e, PrimitiveType::Coincident);
}
Constraint constraint(const std::string& name, const Distance& e) {
  return constraint(name, e, PrimitiveType::Distance, e.length);
}
Constraint constraint(const std::string& name, const Hinge& e) {
  return hinge_constraint(name, e.body_a, e.point_a, e.axis_a, e.body_b, e.point_b, e.axis_b);
}
Constraint constraint(const std::string& name, const Weld& e) {
  return weld_constraint(name, e.body_a, e.body_b, SE3(e.R_ba, e.t_ba));
}

}  // namespace

const std::vector<ElementKind>& element_kinds() {
  static const std::vector<ElementKind> kinds = [] {
    std::vector<ElementKind> out;
    for_each_kind([&](const char* name, auto element) {
      out.push_back({name, std::is_base_of_v<ForceElement, decltype(element)>, {}});
      Describe describe(out.back());
      fields(element, describe);
    });
    return out;
  }();
  return kinds;
}

void SystemBuilder::add(const std::string& kind, const std::string& name, const ElementFields& given) {
  bool known = false;
  for_each_kind([&](const char* k, auto element) {
    if (known || kind != k) return;
    known = true;
    using E = decltype(element);
    constexpr bool is_force = std::is_base_of_v<ForceElement, E>;
    const std::string who = (is_force ? "force '" : "constraint '") + name + "'";
    FromFields from(sys_, who, given);
    fields(element, from);
    from.all_used();
    check(element, sys_.model, [&](const std::string& field, const std::string& what) { from.fail(field, what); });
    if constexpr (is_force) {
      element.name = name;
      sys_.forces.push_back(std::make_shared<E>(std::move(element)));
    } else {
      sys_.constraints.push_back(constraint(name, element));
    }
  });
  if (!known) {
    std::vector<std::string> kinds;
    for (const ElementKind& k : element_kinds()) kinds.push_back(k.name);
    throw ModelError("element '" + name + "': unknown kind '" + kind + "' (known: " + join(kinds) + ")");
  }
}

void SystemBuilder::add_user_constraint(const std::string& name, int rows, std::function<VectorX(const VectorX&)> g,
                                        std::function<MatrixX(const VectorX&)> G) {
  if (rows <= 0) throw ModelError("constraint '" + name + "': rows must be positive");
  Constraint c;
  c.name = name;
  c.user = std::make_shared<UserConstraint>(UserConstraint{rows, std::move(g), std::move(G)});
  sys_.constraints.push_back(std::move(c));
}

void SystemBuilder::add_user_force(const std::string& name, decltype(UserForce::law) law) {
  auto e = std::make_shared<UserForce>();
  e->name = name;
  e->law = std::move(law);
  sys_.forces.push_back(std::move(e));
}

void SystemBuilder::set_actuator(const std::vector<std::string>& channels, bool lag, bool play, const FieldValue& tau,
                                 const FieldValue& delay, const FieldValue& friction, const FieldValue& k_line) {
  auto a = std::make_shared<Actuator>();
  for (const std::string& c : channels) a->channels.push_back(sys_.input_index(c));
  a->has_lag = lag;
  a->has_play = play;
  const auto param = [&](const char* field, const FieldValue& v) {
    try {
      return param_ref(sys_.parameters, v);
    } catch (const ModelError& e) {
      throw ModelError(std::string("actuator.") + field + ": " + e.what());
    }
  };
  a->tau = param("tau", tau), a->delay = param("delay", delay), a->friction = param("friction", friction),
  a->k_line = param("k_line", k_line);
  sys_.actuator = a;
}

}  // namespace alexcore
