// RNEA, CRBA, ABA, nonlinear effects, forward kinematics and the RNEA and ABA
// derivatives on a model read from a file.
//
//   bench_multibody [benchmark flags] MODEL_FILE [STATE_FILE]
//
// MODEL_FILE is a model in the text format of serialize_model (Python:
// model.save(path)); ALEXCORE_BENCH_MODEL may name it instead. STATE_FILE,
// optional, has three lines q, v, a (numbers separated by spaces); without it
// the state is a fixed pseudo-random one. bench/bench_multibody.py writes
// both files for the ALEX tree and runs this. Each benchmark also reports
// allocs_per_call, heap allocations per call counted by the malloc below: the
// algorithms must allocate nothing.
#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdlib>
#include <iostream>
#include <random>

#include "alexcore/algorithms.hpp"
#include "alexcore/serialization.hpp"
#include "state_file.hpp"

// Count every heap allocation (Eigen and operator new both go through malloc).
extern "C" void* __libc_malloc(size_t);
extern "C" void* __libc_calloc(size_t, size_t);
extern "C" void* __libc_realloc(void*, size_t);
static std::atomic<long> g_allocs{0};
extern "C" void* malloc(size_t n) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
extern "C" void* calloc(size_t n, size_t s) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, s);
}
extern "C" void* realloc(void* p, size_t n) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}

using namespace alexcore;

namespace {
struct Setup {
  Model model;
  VectorX q, v, a;
};
Setup* g_setup = nullptr;

// Times f() and reports its heap allocations per call.
template <class F>
void run(benchmark::State& state, F f) {
  f();  // first call may size the workspace
  const long before = g_allocs.load();
  long calls = 0;
  for (auto _ : state) {
    f();
    benchmark::ClobberMemory();
    ++calls;
  }
  state.counters["allocs_per_call"] = double(g_allocs.load() - before) / double(calls ? calls : 1);
}

void BM_rnea(benchmark::State& st) {
  const Setup& s = *g_setup;
  Data d(s.model);
  run(st, [&] { benchmark::DoNotOptimize(rnea(s.model, d, s.q, s.v, s.a).data()); });
}
void BM_crba(benchmark::State& st) {
  const Setup& s = *g_setup;
  Data d(s.model);
  run(st, [&] { benchmark::DoNotOptimize(crba(s.model, d, s.q).data()); });
}
void BM_aba(benchmark::State& st) {
  const Setup& s = *g_setup;
  Data d(s.model);
  run(st, [&] { benchmark::DoNotOptimize(aba(s.model, d, s.q, s.v, s.a).data()); });
}
void BM_nonlinear_effects(benchmark::State& st) {
  const Setup& s = *g_setup;
  Data d(s.model);
  run(st, [&] { benchmark::DoNotOptimize(nonlinear_effects(s.model, d, s.q, s.v).data()); });
}
void BM_forward_kinematics(benchmark::State& st) {
  const Setup& s = *g_setup;
  Data d(s.model);
  run(st, [&] {
    forward_kinematics(s.model, d, s.q, s.v, s.a);
    benchmark::DoNotOptimize(d.a.back().data());
  });
}
void BM_rnea_derivatives(benchmark::State& st) {
  const Setup& s = *g_setup;
  Data d(s.model);
  run(st, [&] { rnea_derivatives(s.model, d, s.q, s.v, s.a); benchmark::DoNotOptimize(d.dtau_dq.data()); });
}
void BM_aba_derivatives(benchmark::State& st) {
  const Setup& s = *g_setup;
  Data d(s.model);
  run(st, [&] { aba_derivatives(s.model, d, s.q, s.v, s.a); benchmark::DoNotOptimize(d.ddq_dq.data()); });
}
BENCHMARK(BM_rnea);
BENCHMARK(BM_crba);
BENCHMARK(BM_aba);
BENCHMARK(BM_nonlinear_effects);
BENCHMARK(BM_forward_kinematics);
BENCHMARK(BM_rnea_derivatives);
BENCHMARK(BM_aba_derivatives);
}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);  // removes the flags it knows
  const char* env = std::getenv("ALEXCORE_BENCH_MODEL");
  const std::string model_path = argc > 1 ? argv[1] : env ? env : "";
  if (model_path.empty() || argc > 3) {
    std::cerr << "usage: " << argv[0] << " [benchmark flags] MODEL_FILE [STATE_FILE]\n"
              << "  (or ALEXCORE_BENCH_MODEL=MODEL_FILE); write MODEL_FILE with model.save(path)\n";
    return 2;
  }
  try {
    static Setup s{read_model_file(model_path), {}, {}, {}};
    if (argc > 2) {
      const BenchState st = read_bench_state(argv[2], s.model.nq, s.model.nv);
      s.q = st.q;
      s.v = st.v;
      s.a = st.a;
      check_configuration(s.model, s.q);
    } else {
      std::mt19937 gen(12345);
      std::normal_distribution<double> n01;
      const auto random = [&](int n) { VectorX x(n); for (auto& e : x) e = n01(gen); return x; };
      s.q = integrate(s.model, neutral(s.model), random(s.model.nv));
      s.v = random(s.model.nv);
      s.a = random(s.model.nv);
    }
    g_setup = &s;
  } catch (const std::exception& e) {
    std::cerr << "bench_multibody: " << e.what() << "\n";
    return 2;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
