"""RNEA, CRBA, ABA, forward kinematics and the RNEA and ABA derivatives: alexcore against
Pinocchio on the ALEX tree.

    bash scripts/bench.sh
    PYTHONPATH=python python3 bench/bench_multibody.py

Writes the ALEX model (alexcore's text format, Model.save), Pinocchio's model of the same tree
(Pinocchio's own text format; built with its API, each universal joint as two revolute joints
through a massless body, tests/trees.py: Pinocchio's composite joint, which its MJCF reader makes,
is slower and its derivatives are not exact) and one random state (q, v, a) to --out, then times,
in this one run:

1. Python level: N calls in a Python loop of alexcore's and Pinocchio's
   bindings on the same model and state, interleaved, best of R repeats.
   Both include each library's binding overhead (argument conversion, a
   fresh NumPy result).
2. C++ level: the Google Benchmark executables build/bench/bench_multibody
   (alexcore) and build/bench/bench_pinocchio (Pinocchio's C++ library from
   the pip package, on the model Pinocchio's Python bindings run), same state,
   median of 5 repetitions of CPU time, the best of 3 alternating runs of the two.
   Without bench_pinocchio, alexcore's C++ is divided by Pinocchio's Python-level time instead, labelled so
   (that ratio favours alexcore by Pinocchio's binding overhead).

Prints one line per algorithm with the ratios alexcore / Pinocchio; the
targets (issue 15) are RNEA derivatives <= 1.2 and RNEA, CRBA, ABA <= 1.0 in C++.
Both sides are built for the default x86-64 target: the pip package's Pinocchio
library is prebuilt so, and -march=native on one side only would compare compilers.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import timeit
from pathlib import Path

import numpy as np
import pinocchio as pin

import alexcore as ac

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from trees import pinocchio_chain  # noqa: E402
from state_file import vectors_text  # noqa: E402


def python_calls(model, data, pm, pd, q, v, a):
    """(name, alexcore call, Pinocchio call) with the same arguments."""
    return [
        ("rnea", lambda: ac.rnea(model, data, q, v, a), lambda: pin.rnea(pm, pd, q, v, a)),
        ("crba", lambda: ac.crba(model, data, q), lambda: pin.crba(pm, pd, q)),
        ("aba", lambda: ac.aba(model, data, q, v, a), lambda: pin.aba(pm, pd, q, v, a)),
        ("forward_kinematics", lambda: ac.forward_kinematics(model, data, q, v, a),
         lambda: pin.forwardKinematics(pm, pd, q, v, a)),
        ("rnea_derivatives", lambda: ac.rnea_derivatives(model, data, q, v, a),
         lambda: pin.computeRNEADerivatives(pm, pd, q, v, a)),
        ("aba_derivatives", lambda: ac.aba_derivatives(model, data, q, v, a),
         lambda: pin.computeABADerivatives(pm, pd, q, v, a)),
    ]


def comparable(result) -> list:
    """A result as a list of arrays; mass matrices and their inverse (Pinocchio fills the upper
    triangle only) and tuples of derivatives are compared on the upper triangle and whole."""
    arrays = list(result) if isinstance(result, tuple) else [result]
    return [np.triu(x) if np.ndim(x) == 2 and k == len(arrays) - 1 else np.asarray(x) for k, x in enumerate(arrays)]


def best_time(f, number, repeats) -> float:
    """Seconds per call: the best of `repeats` loops of `number` calls."""
    return min(timeit.repeat(f, number=number, repeat=repeats)) / number


def cpp_times(exe: Path, model_file: Path, state_file: Path) -> dict[str, tuple[float, float]]:
    """{algorithm: (seconds per call, heap allocations per call or nan)} from a C++ benchmark."""
    out = subprocess.run([str(exe), "--benchmark_format=json", "--benchmark_repetitions=5",
                          "--benchmark_report_aggregates_only=true", str(model_file), str(state_file)],
                         check=True, capture_output=True, text=True).stdout
    res = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        name = b["run_name"].removeprefix("BM_")
        scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3}[b["time_unit"]]
        res[name] = (b["cpu_time"] * scale, b.get("allocs_per_call", float("nan")))
    return res


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--exe", type=Path, default=ROOT / "build/bench/bench_multibody",
                   help="alexcore's C++ benchmark (cmake -DALEXCORE_BENCH=ON); skipped if absent")
    p.add_argument("--pin-exe", type=Path, default=ROOT / "build/bench/bench_pinocchio",
                   help="Pinocchio's C++ benchmark (built beside it when pin is installed)")
    p.add_argument("--out", type=Path, default=None, help="where to write the model and state files")
    p.add_argument("--number", type=int, default=20000, help="calls per timing loop")
    p.add_argument("--repeats", type=int, default=7, help="timing loops per library (best is kept)")
    p.add_argument("--cpp-rounds", type=int, default=3, help="alternate runs of the two C++ benchmarks")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)

    out = args.out or Path(tempfile.mkdtemp(prefix="alexcore-bench-"))
    out.mkdir(parents=True, exist_ok=True)
    model = ac.alex_model()
    model_file, state_file = out / "alex.model", out / "alex.state"
    pin_file = out / "alex.pinocchio.txt"
    model.save(model_file)
    pm = pinocchio_chain(model)
    pm.saveToText(str(pin_file))
    rng = np.random.default_rng(args.seed)
    q = ac.integrate(model, ac.neutral(model), rng.standard_normal(model.nv))
    v, a = rng.standard_normal(model.nv), rng.standard_normal(model.nv)
    state_file.write_text(vectors_text((q, v, a)))
    data, pd = model.create_data(), pm.createData()
    print(f"ALEX tree: {model.nbodies} bodies, nq = {model.nq}, nv = {model.nv}; files in {out}", file=sys.stderr)

    py = {}
    for name, f_ac, f_pin in python_calls(model, data, pm, pd, q, v, a):
        r_ac, r_pin = f_ac(), f_pin()
        if r_ac is not None:   # the same computation on both sides
            if not all(np.allclose(x, y, rtol=1e-8, atol=1e-8) for x, y in zip(*map(comparable, (r_ac, r_pin)))):
                raise SystemExit(f"{name}: alexcore and Pinocchio disagree; not timing different things")
        t_ac, t_pin = [], []
        for _ in range(args.repeats):   # interleaved, so that load changes hit both alike
            t_ac.append(best_time(f_ac, args.number, 1))
            t_pin.append(best_time(f_pin, args.number, 1))
        py[name] = (min(t_ac), min(t_pin))
        print(f"  timed {name}", file=sys.stderr)

    # The two C++ executables alternately, the best median of each kept: a load change during
    # the run then hits both alike.
    cpp, pin_cpp = {}, {}
    for _ in range(args.cpp_rounds):
        for exe, files, best in ((args.exe, model_file, cpp), (args.pin_exe, pin_file, pin_cpp)):
            if exe.exists():
                for name, timing in cpp_times(exe, files, state_file).items():
                    best[name] = min(best.get(name, timing), timing)
    for exe, res in ((args.exe, cpp), (args.pin_exe, pin_cpp)):
        if not res:
            print(f"(no C++ benchmark at {exe}: build with -DALEXCORE_BENCH=ON)", file=sys.stderr)

    base = "pin C++" if pin_cpp else "pin py"
    print(f"{'algorithm':19s} {'alexcore py':>11s} {'pin py':>9s} {'ratio py':>8s}   "
          f"{'alexcore C++':>12s} {base:>9s} {'ratio C++' if pin_cpp else 'C++/pin py':>10s} {'allocs':>6s}")
    for name, (t_ac, t_pin) in py.items():
        line = f"{name:19s} {t_ac * 1e6:9.2f}us {t_pin * 1e6:7.2f}us {t_ac / t_pin:8.2f}   "
        if name in cpp:
            t_cpp, allocs = cpp[name]
            t_base = pin_cpp[name][0] if pin_cpp else t_pin
            line += f"{t_cpp * 1e6:10.2f}us {t_base * 1e6:7.2f}us {t_cpp / t_base:10.2f} {allocs:6.0f}"
        print(line)
    print("ratio py: alexcore / Pinocchio, both called from Python (loop of N calls, best of R, interleaved).")
    if pin_cpp:
        print(f"ratio C++: alexcore / Pinocchio, both C++ Google Benchmark (CPU time, median of 5, best of "
              f"{args.cpp_rounds} alternating runs).")
    else:
        print("C++/pin py: alexcore's C++ benchmark / Pinocchio called from Python: Pinocchio's binding overhead"
              " is in the denominator only, so this flatters alexcore.")
    print("allocs: heap allocations per call in alexcore's C++ (must be 0).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
