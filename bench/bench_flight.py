"""120 s coupled flight of the built-in ALEX model (maneuver card A, flown as
alexcore.simulate_record flies it: from trim, stopping on the input kinks) with every
sensor channel evaluated at 50 Hz (the noise-free C++ sensor model on all
6001 samples, video channels included). The trim is set-up and not timed.

Prints the wall time of the DAE simulation, of the sensor model and their sum
(the best of 3 runs), the real-time factor, and the DAE statistics; the same
with the difference-quotient iteration matrix as the baseline; then the
same flight (the DAE alone) from C++ without Python, when build/bench/bench_dae
is built (`bash scripts/bench.sh bench_dae`).

    PYTHONPATH=python:tests python3 bench/bench_flight.py
"""
import os
import time

import alexcore as ac
from alexcore.mechanics.flight import Flight
from alexcore.config import settings
from alexcore.records.synthetic import _flight_plan
from alexcore.records.sensors import record_meta_template
from state_file import BENCH_DAE, run_bench_dae

RUNS = 3


def fly(flight, t, dl, dr, trim, meta, iteration_matrix="analytic"):
    t0 = time.perf_counter()
    traj = flight.simulate(t, dl, dr, x0=trim, iteration_matrix=iteration_matrix)
    t1 = time.perf_counter()
    ac.measure_trajectory(flight.description, traj.q, traj.v, traj.vdot, meta)
    t2 = time.perf_counter()
    return {"dae": t1 - t0, "measure": t2 - t1, "total": t2 - t0, "stats": traj.stats}


def cpp_flight(flight, t, dl, dr, trim):
    """The DAE of the same flight by the C++ benchmark executable: its system, trim and card A."""
    line = run_bench_dae(flight.system, trim.q, trim.v, flight.parameter_vector(), t[-1] - t[0],
                         flight.input_table(t, dl, dr))
    print("  C++ without Python (best of 5):\n    " + line.replace("\n", "\n    ") if line else
          f"(C++ executable {BENCH_DAE} not built: bash scripts/bench.sh bench_dae)")


def card_a():
    """Card A as alexcore.simulate_record flies it: the flight, its samples and strokes, the trim
    it starts from and the record metadata the sensor model reads."""
    t, dl, dr, meta, heading, _, _ = _flight_plan("A", None, None, record_meta_template())
    flight = Flight.build()
    trim = flight.trim(float(dl[0]), float(dr[0]), heading=heading, position=tuple(settings("synthetic")["start_position_ned_m"]))
    return flight, t, dl, dr, trim, meta


def main():
    flight, t, dl, dr, trim, meta = card_a()
    best = min((fly(flight, t, dl, dr, trim, meta) for _ in range(RUNS)), key=lambda r: r["total"])
    duration = float(t[-1] - t[0])
    rtf = duration / best["total"]
    s = best["stats"]
    print(f"card A, {duration:.0f} s, {t.size} samples at 50 Hz; best of {RUNS} runs; "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores (shared machine: timings are noisy)")
    print(f"  DAE simulation (IDAS)   {best['dae']:7.3f} s wall  ({duration / best['dae']:.0f}x real time)")
    print(f"  sensor model (measure)  {best['measure']:7.3f} s wall")
    print(f"  total                   {best['total']:7.3f} s wall, real-time factor {rtf:.0f}")
    print(f"  DAE stats: {s.steps} steps, {s.residual_evals} residual evaluations, "
          f"{s.jacobian_evals} Jacobian evaluations, {s.error_test_fails} error-test and "
          f"{s.nonlinear_fails} nonlinear failures")
    base = min((fly(flight, t, dl, dr, trim, meta, "differences") for _ in range(RUNS)), key=lambda r: r["total"])
    b = base["stats"]
    print(f"  baseline, the difference-quotient iteration matrix: DAE {base['dae']:.3f} s wall, total "
          f"{base['total']:.3f} s; {b.steps} steps, {b.residual_evals} residual evaluations, {b.jacobian_evals} "
          f"Jacobian evaluations, {b.error_test_fails} error-test and {b.nonlinear_fails} nonlinear failures")
    print(f"  analytic / difference-quotient DAE wall time: {best['dae'] / base['dae']:.2f}")
    cpp_flight(flight, t, dl, dr, trim)
    print(f"target >= 2000x real time (issue 15): {'met' if rtf >= 2000 else 'NOT met'} ({rtf:.0f}x)")


if __name__ == "__main__":
    main()
