// The state file of the benchmarks: three lines q, v, a of numbers separated
// by spaces (bench/bench_multibody.py writes it), shared by alexcore's and
// Pinocchio's benchmark so that both time the same state.
#pragma once

#include <Eigen/Core>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

struct BenchState {
  Eigen::VectorXd q, v, a;
};

inline BenchState read_bench_state(const std::string& path, int nq, int nv) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the state file");
  const auto read = [&](int n, const char* what) {
    std::string line;
    if (!std::getline(in, line)) throw std::runtime_error(path + ": no line for " + what);
    std::istringstream s(line);
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i)
      if (!(s >> x[i])) throw std::runtime_error(path + ": " + what + " needs " + std::to_string(n) + " numbers");
    return x;
  };
  BenchState st;
  st.q = read(nq, "q");
  st.v = read(nv, "v");
  st.a = read(nv, "a");
  return st;
}
