"""alexcore.fit (C++ Levenberg-Marquardt, Ceres) against scipy.optimize.least_squares
over the same simulator (the C++ RK4 integrator calling the Python f and h), both with
forward-difference Jacobians and the same fixed noise weights. Prints the times and their ratio.

    PYTHONPATH=python:tests python3 bench/bench_fit_statespace.py
"""
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import alexcore as ac  # noqa: E402
from test_estimation_statespace import NOISE, START, TRUE, longitudinal_model, manoeuvre, measured  # noqa: E402


def main():
    t, u = manoeuvre(30.0)
    y = measured(t, u, seed=1)
    names = list(TRUE)
    model = longitudinal_model(START)
    R = {o: s * s for o, s in zip(model.outputs, NOISE)}

    t0 = time.perf_counter()
    ours = ac.fit(model, t, u, y, params=names, R=R, progress=False, tolerance=1e-8)
    t_ours = time.perf_counter() - t0

    sim = model.simulator(t, u, free_parameters=names)
    theta0 = np.array([START[n] for n in names])
    calls = [0]

    def residuals(theta):
        calls[0] += 1
        return ((y - sim.simulate(theta)) / NOISE).ravel()

    t0 = time.perf_counter()
    ref = least_squares(residuals, theta0, method="lm", jac="2-point", xtol=1e-10, ftol=1e-10)
    t_ref = time.perf_counter() - t0

    t0 = time.perf_counter()
    central = ac.fit(model, t, u, y, params=names, R=R, progress=False, tolerance=1e-8, finite_difference="central")
    t_central = time.perf_counter() - t0

    theta = np.array([ours.parameters[n].value for n in names])
    std = np.array([ours.parameters[n].std for n in names])
    print(f"alexcore.fit:           {t_ours:7.3f} s, {ours.iterations} iterations, cost {ours.cost:.6f}")
    print(f"scipy least_squares lm: {t_ref:7.3f} s, {calls[0]} simulations, nfev {ref.nfev}")
    print(f"max |difference| / CR std: {np.max(np.abs(theta - ref.x) / std):.2e}")
    theta_c = np.array([central.parameters[n].value for n in names])
    print(f"alexcore.fit central:   {t_central:7.3f} s, {central.iterations} iterations; "
          f"max |forward - central| / CR std: {np.max(np.abs(theta - theta_c) / std):.2e}")
    print(f"ratio scipy / alexcore: {t_ref / t_ours:.2f}")


if __name__ == "__main__":
    main()
