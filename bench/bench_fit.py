"""The fit of the 13 lateral parameters to one 120 s record, as `alexcore demo`
does it (record from card A, seed 1; start values the truth + 20 %; channels
of data/fitting.toml), against the baseline a scientific-Python user would
write over the same C++ simulator.

  alexcore   fitting.fit_records: Ceres Levenberg-Marquardt in C++, the
             Jacobian from IDAS forward sensitivities (data/fitting.toml).
             Run with R estimated (the demo's fit) on both cores and on one
             core, and with R fixed at the record's noise_std (the baseline's
             objective) on one core; the last also with forward differences
             (jacobian="differences", the former default), for the choice.
  baseline   scipy.optimize.least_squares (trf, 2-point differences, x_scale
             the start values) on (measured - simulated) / noise_std, NaNs
             dropped, one fitting.record_simulator called from Python. Not
             'lm': it aborts on a difference trial whose simulation fails
             (docs/estimation.md, Benchmark).

Both use the relative difference step of data/fitting.toml (fd_step 1e-3):
scipy's default (1.5e-8) is far inside the integrator's noise (rtol 1e-6; a
1e-6 step already drowns in it, fitting.toml).
One core means the process pinned to CPU 0; alexcore's fit then runs one
thread (fit_records' default: the cores it may use, at most 2). alexcore's time includes its Cramér-Rao bounds, which
the baseline does not compute. Takes a few minutes.

    PYTHONPATH=python:tests python3 bench/bench_fit.py
"""
import os

ALL_CORES = os.sched_getaffinity(0)
os.sched_setaffinity(0, {0})   # before numpy starts its BLAS threads, so that they stay on CPU 0 too

import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

import alexcore as ac  # noqa: E402
from alexcore.config import settings  # noqa: E402
from alexcore.fitting.flight_fit import fit_records, record_simulator  # noqa: E402
from alexcore.mechanics.flight import Flight  # noqa: E402

CONFIG = settings("fitting")

OFFSET = 0.2        # start values: truth * (1 + OFFSET), as alexcore demo
MAX_NFEV = 60       # baseline steps (trf does not count its difference simulations)


def timed(fn):
    """(wall s, CPU s of all threads, result): CPU below wall means time lost to other jobs."""
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w, time.process_time() - c, out


class WeightedResiduals:
    """(measured - simulated) / noise_std of one record, valid samples only; counts the simulations."""

    def __init__(self, rec, names, start, channels):
        self.sim = record_simulator(Flight.build(params=start), rec, names, channels)
        self.M = np.column_stack([rec.channel(c) for c in channels])
        self.ok = np.isfinite(self.M)
        self.sigma = np.array([rec.noise_std[c] for c in channels])
        self.calls = 0

    def __call__(self, theta):
        self.calls += 1
        return ((self.M - self.sim.simulate(theta)) / self.sigma)[self.ok]

    def cost(self, theta):
        return 0.5 * float(np.sum(self(theta) ** 2))


def main():
    load = os.getloadavg()[0]   # before our own runs add to it
    rec, _ = ac.simulate_record("A", seed=1, name="train", progress=None)
    nominal = Flight.build()
    truth, names = nominal.parameters, nominal.lateral_parameters
    start = {n: truth[n] * (1.0 + OFFSET) for n in names}
    channels = list(CONFIG["channels"])
    fit = lambda noise, jacobian=None: fit_records([rec], params=names, start=start, noise=noise,  # noqa: E731
                                                   progress=False, jacobian=jacobian)

    os.sched_setaffinity(0, ALL_CORES)   # the fit's difference threads inherit this
    both = timed(lambda: fit("estimate"))
    os.sched_setaffinity(0, {0})
    est = timed(lambda: fit("estimate"))
    fixed = timed(lambda: fit("record"))
    differenced = timed(lambda: fit("record", "differences"))

    res = WeightedResiduals(rec, names, start, channels)
    theta0 = np.array([start[n] for n in names])
    base = timed(lambda: least_squares(res, theta0, method="trf", jac="2-point", diff_step=CONFIG["fd_step"],
                                       x_scale=np.abs(theta0), ftol=0.1 * CONFIG["tolerance"], max_nfev=MAX_NFEV))
    lsq, n_base = base[2], res.calls
    cpu_per_sim = base[1] / n_base

    print(f"card A, 120 s, {len(rec.t)} samples, {len(names)} parameters from truth + {100 * OFFSET:.0f} %, "
          f"channels {' '.join(channels)}")
    print(f"load average {load:.2f} before the runs, {os.cpu_count()} cores (shared machine: timings are noisy)")
    rows = [("alexcore, R estimated, both cores", both), ("alexcore, R estimated, one core", est),
            ("alexcore, R = record noise, one core", fixed),
            ("  the same, forward differences", differenced)]
    for label, (wall, cpu, f) in rows:
        r = f.result
        print(f"  {label:38s} {wall:7.1f} s wall ({cpu:6.1f} s CPU), {r.iterations} LM iterations, "
              f"~{cpu / cpu_per_sim:.0f} simulations, NLL {r.cost_initial:.1f} -> {r.cost:.1f}, "
              f"{'converged' if r.converged else 'NOT converged'}")
    print(f"  {'scipy least_squares trf, one core':38s} {base[0]:7.1f} s wall ({base[1]:6.1f} s CPU), "
          f"{lsq.nfev} steps, {lsq.njev} Jacobians, {n_base} simulations, "
          f"{'stopped at max_nfev' if lsq.status == 0 else 'stopped: ' + lsq.message}")
    print(f"  (alexcore's simulations: its CPU time / the baseline's {cpu_per_sim:.3f} s CPU per simulation)")

    estimates = {"alexcore R est": est[2], "alexcore R rec": fixed[2], "differences": differenced[2]}
    theta = {k: np.array([f.fitted_values[n] for n in names]) for k, f in estimates.items()}
    theta["scipy"] = lsq.x
    std = np.array([fixed[2].result.parameters[n].std for n in names])   # Cramér-Rao, R = record noise
    print("\nweighted cost 0.5 sum(((measured - simulated) / noise_std)^2), the baseline's objective:")
    print(f"  start {res.cost(theta0):.2f}   truth {res.cost(np.array([truth[n] for n in names])):.2f}   "
          + "   ".join(f"{k} {res.cost(v):.2f}" for k, v in theta.items()))
    print(f"\n{'parameter':12s} {'truth':>11s} {'start':>11s} " + " ".join(f"{k:>15s}" for k in theta)
          + f" {'CR std':>10s} {'(scipy - R rec) / CR std':>25s}")
    for i, n in enumerate(names):
        print(f"{n:12s} {truth[n]:11.5g} {start[n]:11.5g} " + " ".join(f"{v[i]:15.6g}" for v in theta.values())
              + f" {std[i]:10.3g} {(theta['scipy'][i] - theta['alexcore R rec'][i]) / std[i]:+25.2f}")

    ratio = base[0] / fixed[0]
    print(f"\nratio baseline / alexcore (same objective, one core): {ratio:.1f} x wall, {base[1] / fixed[1]:.1f} x CPU")
    print(f"target < 2 s on one core (issue 15): {'met' if fixed[0] < 2 else 'NOT met'} ({fixed[0]:.1f} s with "
          f"R = record noise, the baseline's objective; with R estimated {est[0]:.1f} s on one core, "
          f"{both[0]:.1f} s on both)")
    print(f"target >= 20x the baseline (issue 15): {'met' if ratio >= 20 else 'NOT met'} ({ratio:.1f} x)")


if __name__ == "__main__":
    main()
