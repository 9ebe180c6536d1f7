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

struct BenchState {
  Eigen::VectorXd q, v, a;
};

inline BenchState read_bench_state(const std::string& path, int nq, int nv) {
  const auto x = read_bench_vectors(path, {{"q", nq}, {"v", nv}, {"a", nv}});
  return {x[0], x[1], x[2]};
}
