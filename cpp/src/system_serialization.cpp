// A System as text: the model's text, then parameters, inputs, constraints,
// force elements and the actuator, one "key value..." field per line. Python
// callables (user constraints, user forces) cannot be written: serialising
// such a system throws naming the element.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <type_traits>

#include "alexcore/serialization.hpp"
#include "element_fields.hpp"

namespace alexcore {

namespace {
constexpr const char* kMagic = "alexcore-system";
constexpr int kVersion = 1;

// A name is one token: no spaces or line breaks.
const std::string& token(const std::string& name, const std::string& what) {
  if (name.empty() || name.find_first_of(" \t\r\n") != std::string::npos)
    throw ModelError(what + " '" + name + "': a name with spaces or line breaks cannot be serialized");
  return name;
}

class Writer {
 public:
  std::ostringstream out;
  Writer& key(const char* k) { out << "  " << k; return *this; }
  Writer& operator<<(double x) { out << ' ' << number(x); return *this; }
  Writer& operator<<(int x) { out << ' ' << x; return *this; }
  Writer& operator<<(const ParamRef& r) { return *this << r.index << r.value; }
  Writer& operator<<(const Vector3& v) { return *this << v[0] << v[1] << v[2]; }
  Writer& operator<<(const Matrix3& m) {
    for (int i = 0; i < 3; ++i) *this << Vector3(m.row(i).transpose());
    return *this;
  }
  Writer& operator<<(const VectorX& v) {
    *this << static_cast<int>(v.size());
    for (double x : v) *this << x;
    return *this;
  }
  void end() { out << '\n'; }
};

// Reads "key value..." lines, naming the line and the element on errors.
class Reader {
 public:
  Reader(const std::string& text, int first_line) : in_(text), line_no_(first_line) {}
  std::string context;  // the element being read

  // The next non-blank line's key; its fields follow.
  std::string next(const std::string& want) {
    std::string text;
    do {
      if (!std::getline(in_, text)) fail("unexpected end of text, expected '" + want + "'");
      ++line_no_;
    } while (text.find_first_not_of(" \t\r") == std::string::npos);
    fields_.clear();
    fields_.str(text);
    std::string k;
    fields_ >> k;
    return k;
  }
  void line(const std::string& want) {
    const std::string k = next(want);
    if (k != want) fail("expected '" + want + "', got '" + k + "'");
  }
  bool at_end() {
    std::string rest;
    while (std::getline(in_, rest))
      if (rest.find_first_not_of(" \t\r") != std::string::npos) return false;
    return true;
  }
  double num() {
    std::string s;
    if (!(fields_ >> s)) fail("a number is missing");
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(s.c_str(), &end);
    if (*end != '\0' || errno == ERANGE) fail("'" + s + "' is not a number");
    if (!std::isfinite(x)) fail("'" + s + "' is not a finite number");
    return x;
  }
  int integer(int lo, int hi) {
    const double x = num();
    if (x != static_cast<int>(x) || x < lo || x > hi)
      fail(number(x) + " is not an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(x);
  }
  std::string word() {
    std::string s;
    if (!(fields_ >> s)) fail("a name is missing");
    return s;
  }
  ParamRef ref(int n_params) {
    ParamRef r;
    r.index = integer(-1, n_params - 1);
    r.value = num();
    return r;
  }
  Vector3 vec3() {  // one read per statement: argument order is unspecified
    Vector3 v;
    for (int i = 0; i < 3; ++i) v[i] = num();
    return v;
  }
  Matrix3 mat3() {
    Matrix3 m;
    for (int i = 0; i < 3; ++i) m.row(i) = vec3().transpose();
    return m;
  }
  VectorX vecx() {
    VectorX v(integer(0, 1000000));
    for (auto& x : v) x = num();
    return v;
  }
  void done() {
    std::string extra;
    if (fields_ >> extra) fail("unexpected '" + extra + "' at the end of the line");
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw ModelError("system text, line " + std::to_string(line_no_) + (context.empty() ? "" : " (" + context + ")") +
                     ": " + what);
  }

 private:
  std::istringstream in_, fields_;
  int line_no_;
};

// Writes an element's fields line by line (element_fields.hpp).
class FieldWriter {
 public:
  explicit FieldWriter(Writer& w) : w_(w) {}
  void line(const char* key) {
    if (started_) w_.end();
    started_ = true;
    w_.key(key);
  }
  template <class T>
  void operator()(FieldType, const std::string&, const T& member, element_fields::Need) {
    if constexpr (std::is_same_v<T, bool>) w_ << int(member);
    else if constexpr (std::is_same_v<T, std::array<int, 3>>) w_ << member[0] << member[1] << member[2];
    else w_ << member;
  }
  void finish() { w_.end(); }

 private:
  Writer& w_;
  bool started_ = false;
};

// Reads an element's fields line by line, each within the model's bodies, inputs and parameters.
class FieldReader {
 public:
  FieldReader(Reader& r, int np, int nb, int ni) : r_(r), np_(np), nb_(nb), ni_(ni) {}
  void line(const char* key) {
    if (started_) r_.done();
    started_ = true;
    r_.line(key);
  }
  template <class T>
  void operator()(FieldType type, const std::string&, T& member, element_fields::Need) {
    if constexpr (std::is_same_v<T, int>) member = integer(type);
    else if constexpr (std::is_same_v<T, ParamRef>) member = r_.ref(np_);
    else if constexpr (std::is_same_v<T, double>) member = r_.num();
    else if constexpr (std::is_same_v<T, bool>) member = r_.integer(0, 1);
    else if constexpr (std::is_same_v<T, Vector3>) member = r_.vec3();
    else if constexpr (std::is_same_v<T, Matrix3>) member = r_.mat3();
    else if constexpr (std::is_same_v<T, VectorX>) member = r_.vecx();
    else for (int& channel : member) channel = r_.integer(-1, ni_ - 1);  // the gusts
  }
  void finish() { r_.done(); }

 private:
  int integer(FieldType type) {
    switch (type) {
      case FieldType::BodyOrWorld: return r_.integer(-1, nb_ - 1);
      case FieldType::Body: return r_.integer(0, nb_ - 1);
      case FieldType::Input: return r_.integer(0, ni_ - 1);
      default: return r_.integer(0, 5);  // a dof
    }
  }
  Reader& r_;
  int np_, nb_, ni_;
  bool started_ = false;
};

void write_force(Writer& w, const ForceElement& f) {
  const std::string& name = token(f.name, "force element");
  bool known = false;
  element_fields::for_each_kind([&](const char* kind, auto element) {
    using E = decltype(element);
    if constexpr (std::is_base_of_v<ForceElement, E>) {
      const auto* e = dynamic_cast<const E*>(&f);
      if (!e) return;
      known = true;
      w.out << "force " << kind << ' ' << name << '\n';
      element = *e;
      FieldWriter fields(w);
      element_fields::fields(element, fields);
      fields.finish();
    }
  });
  if (!known)
    throw ModelError("force element '" + f.name + "': a user-defined force (a Python callable) cannot be serialized");
}

// Body indices (-1: world) and input channels are checked against the model (nb bodies, ni inputs), then the
// element as the builder checks it.
std::shared_ptr<ForceElement> read_force(Reader& r, const std::string& type, int np, const Model& model, int ni) {
  std::shared_ptr<ForceElement> out;
  element_fields::for_each_kind([&](const char* kind, auto element) {
    using E = decltype(element);
    if constexpr (std::is_base_of_v<ForceElement, E>) {
      if (type != kind) return;
      FieldReader fields(r, np, model.nbodies(), ni);
      element_fields::fields(element, fields);
      fields.finish();
      element_fields::check(element, model, [&](const std::string& field, const std::string& what) {
        r.fail(field + ": " + what);
      });
      out = std::make_shared<E>(std::move(element));
    }
  });
  if (!out) r.fail("unknown force element type '" + type + "'");
  return out;
}

const char* primitive_name(PrimitiveType t) {
  return t == PrimitiveType::Coincident ? "coincident" : t == PrimitiveType::Distance ? "distance" : "perpendicular";
}
}  // namespace

std::string serialize_system(const System& sys) {
  Writer w;
  w.out << kMagic << ' ' << kVersion << '\n' << serialize_model(sys.model);
  w.out << "parameters " << sys.parameters.names.size() << '\n';
  for (size_t i = 0; i < sys.parameters.names.size(); ++i)
    w.out << "  param " << token(sys.parameters.names[i], "parameter") << ' ' << number(sys.parameters.values[i]) << '\n';
  w.out << "inputs " << sys.input_names.size() << '\n';
  for (const std::string& n : sys.input_names) w.out << "  input " << token(n, "input") << '\n';
  w.out << "constraints " << sys.constraints.size() << '\n';
  for (const Constraint& c : sys.constraints) {
    if (c.user) throw ModelError("constraint '" + c.name + "': a user-defined constraint (a Python callable) cannot be serialized");
    w.out << "constraint " << token(c.name, "constraint") << ' ' << c.parts.size() << '\n';
    for (const Primitive& p : c.parts)
      (w.key(primitive_name(p.type)) << p.body_a << p.a << p.body_b << p.b << p.length).end();
  }
  w.out << "forces " << sys.forces.size() << '\n';
  for (const auto& f : sys.forces) write_force(w, *f);
  if (const Actuator* a = sys.actuator.get()) {
    w.out << "actuator 1\n";
    VectorX ch(a->channels.size());
    for (size_t i = 0; i < a->channels.size(); ++i) ch[i] = a->channels[i];
    (w.key("channels") << ch).end();
    (w.key("stages") << int(a->has_lag) << int(a->has_play) << a->tau_play).end();
    (w.key("law") << a->tau << a->delay << a->friction << a->k_line).end();
  } else {
    w.out << "actuator 0\n";
  }
  w.out << "end-system\n";
  return w.out.str();
}

System deserialize_system(const std::string& text) {
  const std::string magic = std::string(kMagic) + " " + std::to_string(kVersion);
  const auto first_nl = text.find('\n');
  if (first_nl == std::string::npos || text.compare(0, first_nl, magic) != 0)
    throw ModelError("system text, line 1: expected '" + magic + "' (got '" + text.substr(0, std::min(first_nl, size_t(60))) + "')");
  // The model's own text runs from line 2 through its "end" line.
  const auto model_end = text.find("\nend\n", first_nl);
  if (model_end == std::string::npos) throw ModelError("system text: the model's 'end' line is missing");
  System sys;
  try {
    sys.model = deserialize_model(text.substr(first_nl + 1, model_end + 5 - (first_nl + 1)));
  } catch (const ModelError& e) {
    throw ModelError(std::string("system text, in the model: ") + e.what());
  }
  const int lines_before = static_cast<int>(std::count(text.begin(), text.begin() + model_end + 5, '\n'));
  Reader r(text.substr(model_end + 5), lines_before);
  const int nb = sys.model.nbodies();

  r.line("parameters");
  const int n_params = r.integer(0, 1000000);
  for (int i = 0; i < n_params; ++i) {
    r.line("param");
    const std::string name = r.word();
    sys.parameters.add(name, r.num());
    r.done();
  }
  r.line("inputs");
  const int n_inputs = r.integer(0, 1000000);
  for (int i = 0; i < n_inputs; ++i) {
    r.line("input");
    sys.input_names.push_back(r.word());
  }
  r.line("constraints");
  const int n_constraints = r.integer(0, 1000000);
  for (int i = 0; i < n_constraints; ++i) {
    r.line("constraint");
    Constraint c;
    c.name = r.word();
    r.context = "constraint '" + c.name + "'";
    const int parts = r.integer(1, 1000);
    for (int k = 0; k < parts; ++k) {
      const std::string type = r.next("a primitive");
      Primitive p;
      if (type == "coincident") p.type = PrimitiveType::Coincident;
      else if (type == "distance") p.type = PrimitiveType::Distance;
      else if (type == "perpendicular") p.type = PrimitiveType::Perpendicular;
      else r.fail("unknown primitive '" + type + "'");
      p.body_a = r.integer(-1, nb - 1), p.a = r.vec3(), p.body_b = r.integer(-1, nb - 1), p.b = r.vec3();
      p.length = r.num();
      r.done();
      c.parts.push_back(p);
    }
    sys.constraints.push_back(std::move(c));
    r.context.clear();
  }
  r.line("forces");
  const int n_forces = r.integer(0, 1000000);
  for (int i = 0; i < n_forces; ++i) {
    r.line("force");
    const std::string type = r.word(), name = r.word();
    r.context = "force element '" + name + "'";
    auto f = read_force(r, type, n_params, sys.model, n_inputs);
    f->name = name;
    sys.forces.push_back(f);
    r.context.clear();
  }
  r.line("actuator");
  if (r.integer(0, 1)) {
    r.context = "actuator";
    auto a = std::make_shared<Actuator>();
    r.line("channels");
    for (double c : r.vecx()) {
      if (c != static_cast<int>(c) || c < 0 || c >= n_inputs) r.fail("channel " + number(c) + " is not an input");
      a->channels.push_back(static_cast<int>(c));
    }
    r.line("stages");
    a->has_lag = r.integer(0, 1), a->has_play = r.integer(0, 1), a->tau_play = r.num();
    r.line("law");
    a->tau = r.ref(n_params), a->delay = r.ref(n_params), a->friction = r.ref(n_params), a->k_line = r.ref(n_params);
    sys.actuator = a;
    r.context.clear();
  }
  r.line("end-system");
  if (!r.at_end()) r.fail("text after 'end-system'");
  return sys;
}

System read_system_file(const std::string& path) {
  const std::string text = read_text_file(path, "system");
  try {
    return deserialize_system(text);
  } catch (const ModelError& e) {
    throw ModelError(path + ": " + e.what());
  }
}

}  // namespace alexcore
