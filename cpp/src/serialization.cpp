#include "alexcore/serialization.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace alexcore {

namespace {
constexpr const char* kMagic = "alexcore-model";
constexpr int kVersion = 1;

void put(std::ostream& out, const char* key, const double* x, int n) {
  out << "  " << key;
  for (int i = 0; i < n; ++i) out << ' ' << number(x[i]);
  out << '\n';
}

// Reads the text one "key value..." line at a time, keeping the line number for errors.
class Reader {
 public:
  explicit Reader(const std::string& text) : in_(text) {}

  // The next non-blank, non-comment line split into its key and the rest.
  bool next(std::string& key, std::string& rest) {
    std::string line;
    while (std::getline(in_, line)) {
      ++line_no_;
      const auto b = line.find_first_not_of(" \t\r");
      if (b == std::string::npos || line[b] == '#') continue;
      const auto e = line.find_last_not_of(" \t\r");
      line = line.substr(b, e - b + 1);
      const auto sp = line.find(' ');
      key = line.substr(0, sp);
      rest = sp == std::string::npos ? "" : line.substr(line.find_first_not_of(' ', sp));
      return true;
    }
    return false;
  }
  // The next line, which must have this key.
  std::string expect(const std::string& want) {
    std::string key, rest;
    if (!next(key, rest)) fail("unexpected end of text, expected '" + want + "'");
    if (key != want) fail("expected '" + want + "', got '" + key + "'");
    return rest;
  }
  template <int N>
  Eigen::Matrix<double, N, 1> numbers(const std::string& key) {
    const std::string rest = expect(key);
    Eigen::Matrix<double, N, 1> x;
    const char* p = rest.c_str();
    for (int i = 0; i < N; ++i) {
      char* end = nullptr;
      errno = 0;
      x[i] = std::strtod(p, &end);
      if (end == p || errno == ERANGE) fail("'" + key + "' needs " + std::to_string(N) + " numbers");
      if (!std::isfinite(x[i])) fail("'" + key + "' needs finite numbers");
      p = end;
    }
    while (*p == ' ') ++p;
    if (*p != '\0') fail("'" + key + "' has more than " + std::to_string(N) + " numbers");
    return x;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw ModelError("model text, line " + std::to_string(line_no_) + ": " + what);
  }
  int line() const { return line_no_; }

 private:
  std::istringstream in_;
  int line_no_ = 0;
};
}  // namespace

std::string serialize_model(const Model& model) {
  std::ostringstream out;
  out << kMagic << ' ' << kVersion << '\n';
  out << "gravity " << number(model.gravity.x()) << ' ' << number(model.gravity.y()) << ' '
      << number(model.gravity.z()) << '\n';
  out << "bodies " << model.nbodies() << '\n';
  for (int i = 0; i < model.nbodies(); ++i) {
    const Joint& j = model.joints[i];
    const Body& b = model.bodies[i];
    // The name is the rest of its line, trimmed.
    if (b.name.find_first_of("\n\r") != std::string::npos || b.name.front() == ' ' || b.name.back() == ' ')
      throw ModelError("body '" + b.name + "': a name with a line break or edge spaces cannot be serialized");
    out << "body " << b.name << '\n';
    out << "  parent " << (j.parent < 0 ? std::string("world") : model.bodies[j.parent].name) << '\n';
    out << "  joint " << joint_type_name(j.type) << '\n';
    const Matrix3 Rt = j.placement.R.transpose();  // row-major
    put(out, "rotation", Rt.data(), 9);
    put(out, "translation", j.placement.t.data(), 3);
    put(out, "axis", j.axis.data(), 3);
    put(out, "axis2", j.axis2.data(), 3);
    put(out, "mass", &b.inertia.mass, 1);
    put(out, "com", b.inertia.com.data(), 3);
    const Matrix3 It = b.inertia.I_com.transpose();
    put(out, "inertia", It.data(), 9);
  }
  out << "end\n";
  return out.str();
}

Model deserialize_model(const std::string& text) {
  Reader r(text);
  const std::string version = r.expect(kMagic);
  if (version != std::to_string(kVersion))
    r.fail("format version '" + version + "' is not supported (this build reads version " +
           std::to_string(kVersion) + ")");
  ModelBuilder builder;
  builder.set_gravity(r.numbers<3>("gravity"));
  const std::string count = r.expect("bodies");
  char* end = nullptr;
  const long n = std::strtol(count.c_str(), &end, 10);
  if (end == count.c_str() || *end != '\0' || n < 1 || n > 1000000) r.fail("'bodies' needs a positive count");
  for (long k = 0; k < n; ++k) {
    const std::string name = r.expect("body");
    const int body_line = r.line();
    const std::string parent = r.expect("parent");
    const std::string joint = r.expect("joint");
    const Eigen::Matrix<double, 9, 1> R = r.numbers<9>("rotation");
    const Vector3 t = r.numbers<3>("translation");
    const Vector3 axis = r.numbers<3>("axis");
    const Vector3 axis2 = r.numbers<3>("axis2");
    Inertia I;
    I.mass = r.numbers<1>("mass")[0];
    I.com = r.numbers<3>("com");
    const Eigen::Matrix<double, 9, 1> Ic = r.numbers<9>("inertia");
    I.I_com = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Ic.data());
    try {
      builder.add_body(name, parent, joint_type_from_name(joint),
                       SE3(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R.data()), t), I,
                       axis, axis2);
    } catch (const ModelError& e) {
      throw ModelError("model text, line " + std::to_string(body_line) + ": " + e.what());
    }
  }
  r.expect("end");
  std::string key, rest;
  if (r.next(key, rest)) r.fail("text after 'end'");
  return builder.build();
}

std::string number(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::vector<std::string> number_fields(const Eigen::Ref<const VectorX>& values) {
  std::vector<std::string> out;
  out.reserve(static_cast<size_t>(values.size()));
  for (const double x : values) out.push_back(std::isnan(x) ? std::string() : number(x));
  return out;
}

std::string read_text_file(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelError(path + ": cannot open the " + what + " file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Model read_model_file(const std::string& path) {
  const std::string text = read_text_file(path, "model");
  try {
    return deserialize_model(text);
  } catch (const ModelError& e) {
    throw ModelError(path + ": " + e.what());
  }
}

}  // namespace alexcore
