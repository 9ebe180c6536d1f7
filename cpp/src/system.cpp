#include <algorithm>
#include <cmath>
#include <sstream>

#include "alexcore/algorithms.hpp"
#include "alexcore/parameter_check.hpp"
#include "alexcore/system.hpp"

namespace alexcore {

int Parameters::index(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  throw ModelError("unknown parameter '" + name + "'");
}

int Parameters::add(const std::string& name, double value) {
  if (!std::isfinite(value)) throw ModelError("parameter '" + name + "': the value must be finite, got " + std::to_string(value));
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) {
      values[i] = value;
      return static_cast<int>(i);
    }
  names.push_back(name);
  values.conservativeResize(values.size() + 1);
  values[values.size() - 1] = value;
  return static_cast<int>(names.size()) - 1;
}

void check_parameter_values(const System& sys, const VectorX& p) {
  for (int i = 0; i < p.size(); ++i)
    if (!std::isfinite(p[i])) {
      std::ostringstream m;
      m << "parameter '" << (i < static_cast<int>(sys.parameters.names.size()) ? sys.parameters.names[i]
                                                                              : "p[" + std::to_string(i) + "]")
        << "' is " << p[i];
      throw ModelError(m.str());
    }
}

void InputTable::check() const {
  if (u.cols() != static_cast<int>(names.size()) || u.rows() != t.size())
    throw ModelError("input table: u must be (len(t) x n_inputs)");
  if (t.size() == 0) throw ModelError("input table: no samples");
  for (int i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || (i > 0 && t[i] <= t[i - 1])) {
      std::ostringstream m;
      m << "input table: time must be finite and strictly increasing (sample " << i << ", t = " << t[i] << ")";
      throw ModelError(m.str());
    }
    for (int c = 0; c < u.cols(); ++c)
      if (!std::isfinite(u(i, c))) {
        std::ostringstream m;
        m << "input table: channel '" << names[c] << "' is not finite at t = " << t[i];
        throw ModelError(m.str());
      }
  }
}

void InputTable::eval(double time, VectorX& out) const {
  const int n = static_cast<int>(t.size());
  out.resize(u.cols());
  if (time <= t[0]) { out = u.row(0).transpose(); return; }
  if (time >= t[n - 1]) { out = u.row(n - 1).transpose(); return; }
  const int i = static_cast<int>(std::upper_bound(t.data(), t.data() + n, time) - t.data()) - 1;
  const double s = (time - t[i]) / (t[i + 1] - t[i]);
  out = ((1.0 - s) * u.row(i) + s * u.row(i + 1)).transpose();
}

std::vector<double> InputTable::kinks() const {
  std::vector<double> out;
  const int n = static_cast<int>(t.size());
  for (int i = 1; i + 1 < n; ++i)
    for (int c = 0; c < u.cols(); ++c) {
      // Slopes compared as increments over the later interval, to round-off of the channel's values.
      const double before = (u(i, c) - u(i - 1, c)) * (t[i + 1] - t[i]) / (t[i] - t[i - 1]);
      const double after = u(i + 1, c) - u(i, c);
      const double scale = std::max({std::abs(u(i - 1, c)), std::abs(u(i, c)), std::abs(u(i + 1, c))});
      if (std::abs(after - before) > 1e-12 * scale) {
        out.push_back(t[i]);
        break;
      }
    }
  return out;
}

int Constraint::rows() const {
  if (user) return user->rows;
  int r = 0;
  for (const Primitive& p : parts) r += p.rows();
  return r;
}

int System::n_constraint_rows() const {
  int r = 0;
  for (const Constraint& c : constraints) r += c.rows();
  return r;
}

int System::input_index(const std::string& name) const {
  for (size_t i = 0; i < input_names.size(); ++i)
    if (input_names[i] == name) return static_cast<int>(i);
  throw ModelError("unknown input channel '" + name + "'");
}

std::string constraint_row_name(const System& sys, int row) {
  for (const Constraint& c : sys.constraints) {
    if (row < c.rows()) return c.name;
    row -= c.rows();
  }
  return "?";
}

}  // namespace alexcore
