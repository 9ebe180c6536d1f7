// The baseline of bench_multibody: Pinocchio's C++ RNEA, CRBA, ABA, forward
// kinematics and RNEA/ABA derivatives on the same tree and the same state file.
//
//   bench_pinocchio [benchmark flags] PINOCCHIO_MODEL_TEXT STATE_FILE
//
// PINOCCHIO_MODEL_TEXT is Pinocchio's own text serialization of the model
// (Python: tests/trees.py's pinocchio_chain(model).saveToText(path)), so this runs
// exactly the model Pinocchio's Python bindings run. Built with
// -DALEXCORE_BENCH=ON when the pip package `pin` (which ships Pinocchio's C++
// library under cmeel.prefix) is found. bench/bench_multibody.py runs it.
#include <benchmark/benchmark.h>

#include <iostream>

#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

#include "../state_file.hpp"

namespace {
pinocchio::Model g_model;
Eigen::VectorXd g_q, g_v, g_a;

void BM_rnea(benchmark::State& st) {
  pinocchio::Data d(g_model);
  for (auto _ : st) benchmark::DoNotOptimize(pinocchio::rnea(g_model, d, g_q, g_v, g_a).data());
}
void BM_crba(benchmark::State& st) {
  pinocchio::Data d(g_model);
  for (auto _ : st) benchmark::DoNotOptimize(pinocchio::crba(g_model, d, g_q).data());
}
void BM_aba(benchmark::State& st) {
  pinocchio::Data d(g_model);
  for (auto _ : st) benchmark::DoNotOptimize(pinocchio::aba(g_model, d, g_q, g_v, g_a).data());
}
void BM_forward_kinematics(benchmark::State& st) {
  pinocchio::Data d(g_model);
  for (auto _ : st) {
    pinocchio::forwardKinematics(g_model, d, g_q, g_v, g_a);
    benchmark::DoNotOptimize(d.a.back().toVector().data());
  }
}
void BM_rnea_derivatives(benchmark::State& st) {
  pinocchio::Data d(g_model);
  for (auto _ : st) {
    pinocchio::computeRNEADerivatives(g_model, d, g_q, g_v, g_a);
    benchmark::DoNotOptimize(d.dtau_dq.data());
  }
}
void BM_aba_derivatives(benchmark::State& st) {
  pinocchio::Data d(g_model);
  for (auto _ : st) {
    pinocchio::computeABADerivatives(g_model, d, g_q, g_v, g_a);
    benchmark::DoNotOptimize(d.ddq_dq.data());
  }
}
BENCHMARK(BM_rnea);
BENCHMARK(BM_crba);
BENCHMARK(BM_aba);
BENCHMARK(BM_forward_kinematics);
BENCHMARK(BM_rnea_derivatives);
BENCHMARK(BM_aba_derivatives);
}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (argc != 3) {
    std::cerr << "usage: " << argv[0] << " [benchmark flags] PINOCCHIO_MODEL_TEXT STATE_FILE\n";
    return 2;
  }
  try {
    g_model.loadFromText(argv[1]);
    const BenchState st = read_bench_state(argv[2], g_model.nq, g_model.nv);
    g_q = st.q;
    g_v = st.v;
    g_a = st.a;
  } catch (const std::exception& e) {
    std::cerr << "bench_pinocchio: " << e.what() << "\n";
    return 2;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
