// A System as text: the model's text, then parameters, inputs, constraints,
// force elements and the actuator, one "key value..." field per line. Python
// callables (user constraints, user forces) cannot be written: serialising
// such a system throws naming the element.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "alexcore/aerodynamics.hpp"
#include "alexcore/serialization.hpp"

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

void write_force(Writer& w, const ForceElement& f) {
  const std::string& name = token(f.name, "force element");
  if (auto* e = dynamic_cast<const JointSpringDamper*>(&f)) {
    w.out << "force joint_spring_damper " << name << '\n';
    (w.key("joint") << e->body << e->dof).end();
    (w.key("law") << e->stiffness << e->damping << e->q_ref).end();
  } else if (auto* e = dynamic_cast<const PointSpringDamper*>(&f)) {
    w.out << "force point_spring_damper " << name << '\n';
    (w.key("points") << e->body_a << e->a << e->body_b << e->b).end();
    (w.key("law") << e->stiffness << e->damping << e->rest_length << int(e->tension_only)).end();
    (w.key("curve") << e->curve_x << e->curve_f).end();
  } else if (auto* e = dynamic_cast<const ControlLine*>(&f)) {
    w.out << "force control_line " << name << '\n';
    (w.key("points") << e->body_a << e->a << e->body_b << e->b).end();
    (w.key("law") << e->input << e->F0 << e->k << e->gain).end();
  } else if (auto* e = dynamic_cast<const ParafoilAerodynamics*>(&f)) {
    w.out << "force parafoil_aerodynamics " << name << '\n';
    (w.key("bodies") << e->canopy << e->capsule << e->canopy_cg << e->canopy_axes).end();
    (w.key("inputs") << e->delta_l << e->delta_r << int(e->isa)).end();
    (w.key("wind") << e->wind.speed << e->wind.from_deg << e->wind.north << e->wind.east << e->wind.gust_u
                   << e->wind.gust_v << e->wind.gust_w).end();
    w.key("coefficients");
    for (const ParamRef& r : e->coef) w << r;
    w.end();
  } else if (auto* e = dynamic_cast<const ApparentMass*>(&f)) {
    w.out << "force apparent_mass " << name << '\n';
    (w.key("bodies") << e->canopy << e->canopy_cg << e->canopy_axes << e->tau).end();
    (w.key("law") << e->scale << e->a_star << e->t_star << e->rho << e->b << e->c).end();
  } else {
    throw ModelError("force element '" + f.name + "': a user-defined force (a Python callable) cannot be serialized");
  }
}

// Body indices (-1: world) and input channels are checked against the model (nb bodies, ni inputs).
std::shared_ptr<ForceElement> read_force(Reader& r, const std::string& type, int np, int nb, int ni) {
  const auto body = [&](bool world_ok) { return r.integer(world_ok ? -1 : 0, nb - 1); };
  const auto input = [&](bool none_ok) { return r.integer(none_ok ? -1 : 0, ni - 1); };
  const auto points = [&](auto& e) {  // "points body_a a body_b b" of a two-point element
    r.line("points");
    e.body_a = body(true), e.a = r.vec3(), e.body_b = body(true), e.b = r.vec3();
  };
  if (type == "joint_spring_damper") {
    auto e = std::make_shared<JointSpringDamper>();
    r.line("joint");
    e->body = body(false), e->dof = r.integer(0, 5);
    r.line("law");
    e->stiffness = r.ref(np), e->damping = r.ref(np), e->q_ref = r.ref(np);
    return e;
  }
  if (type == "point_spring_damper") {
    auto e = std::make_shared<PointSpringDamper>();
    points(*e);
    r.line("law");
    e->stiffness = r.ref(np), e->damping = r.ref(np), e->rest_length = r.ref(np), e->tension_only = r.integer(0, 1);
    r.line("curve");
    e->curve_x = r.vecx(), e->curve_f = r.vecx();
    return e;
  }
  if (type == "control_line") {
    auto e = std::make_shared<ControlLine>();
    points(*e);
    r.line("law");
    e->input = input(false), e->F0 = r.ref(np), e->k = r.ref(np), e->gain = r.ref(np);
    return e;
  }
  if (type == "parafoil_aerodynamics") {
    auto e = std::make_shared<ParafoilAerodynamics>();
    r.line("bodies");
    e->canopy = body(false), e->capsule = body(false), e->canopy_cg = r.vec3(),
    e->canopy_axes = r.mat3();
    r.line("inputs");
    e->delta_l = input(false), e->delta_r = input(false), e->isa = r.integer(0, 1);
    r.line("wind");
    e->wind.speed = r.ref(np), e->wind.from_deg = r.ref(np), e->wind.north = r.ref(np), e->wind.east = r.ref(np);
    e->wind.gust_u = input(true), e->wind.gust_v = input(true),
    e->wind.gust_w = input(true);
    r.line("coefficients");
    for (ParamRef& c : e->coef) c = r.ref(np);
    return e;
  }
  if (type == "apparent_mass") {
    auto e = std::make_shared<ApparentMass>();
    r.line("bodies");
    e->canopy = body(false), e->canopy_cg = r.vec3(), e->canopy_axes = r.mat3(), e->tau = r.num();
    r.line("law");
    e->scale = r.ref(np), e->a_star = r.ref(np), e->t_star = r.ref(np), e->rho = r.ref(np), e->b = r.ref(np),
    e->c = r.ref(np);
    return e;
  }
  r.fail("unknown force element type '" + type + "'");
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
    auto f = read_force(r, type, n_params, nb, n_inputs);
    if (auto* j = dynamic_cast<JointSpringDamper*>(f.get()); j && j->dof >= sys.model.joints[j->body].nv)
      r.fail("joint of body " + std::to_string(j->body) + " has no dof " + std::to_string(j->dof));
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
