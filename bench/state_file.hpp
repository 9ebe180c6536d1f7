// The state files of the C++ benchmarks: one line of numbers separated by
// spaces per vector (the Python benchmark scripts write them), so that
// alexcore's and Pinocchio's executables time the same state.
#pragma once

#include <Eigen/Core>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

// One vector per (name, size), in file order.
inline std::vector<Eigen::VectorXd> read_bench_vectors(const std::string& path,
                                                       const std::vector<std::pair<std::string, int>>& spec) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the state file");
  std::vector<Eigen::VectorXd> out;
  for (const auto& [what, n] : spec) {
    std::string line;
    if (!std::getline(in, line)) throw std::runtime_error(path + ": no line for " + what);
    std::istringstream s(line);
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i)
      if (!(s >> x[i])) throw std::runtime_error(path + ": " + what + " needs " + std::to_string(n) + " numbers");
    out.push_back(x);
  }
  return out;
}

// An input table: a line of channel names, then one line "t u_1 ... u_n" per sample.
struct BenchInputs {
  std::vector<std::string> names;
  Eigen::VectorXd t;
  Eigen::MatrixXd u;
};

inline BenchInputs read_bench_inputs(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the input table");
  BenchInputs out;
  std::string line, name;
  std::getline(in, line);
  for (std::istringstream s(line); s >> name;) out.names.push_back(name);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::vector<double> row(out.names.size() + 1);
    for (double& x : row)
      if (!(s >> x)) throw std::runtime_error(path + ": line " + std::to_string(rows.size() + 2) + " needs t and " +
                                              std::to_string(out.names.size()) + " inputs");
    rows.push_back(row);
  }
  out.t.resize(static_cast<int>(rows.size()));
  out.u.resize(static_cast<int>(rows.size()), static_cast<int>(out.names.size()));
  for (int k = 0; k < out.t.size(); ++k) {
    out.t[k] = rows[k][0];
    for (int c = 0; c < out.u.cols(); ++c) out.u(k, c) = rows[k][c + 1];
  }
  return out;
}

struct BenchState {
  Eigen::VectorXd q, v, a;
};

inline BenchState read_bench_state(const std::string& path, int nq, int nv) {
  const auto x = read_bench_vectors(path, {{"q", nq}, {"v", nv}, {"a", nv}});
  return {x[0], x[1], x[2]};
}
