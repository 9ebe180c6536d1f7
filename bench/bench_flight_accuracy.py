"""The flight of bench_flight.py (card A from trim) at given simulation options, against a
reference run at rtol 1e-10, atol_q 1e-12, atol_v 1e-10: the integrator's counts and the
largest errors over the 6001 samples of the capsule position [m], the other coordinates, the
velocities, the accelerations v' and the 26 noise-free sensor channels (relative to each
channel's range). These are the columns of the lever table in docs/dae.md ("What sets the
step in flight"); the reference takes ~7 s.

    PYTHONPATH=python:tests python3 bench/bench_flight_accuracy.py '{}' '{"rtol": 1e-5}' ...

Each argument is one run's options (SimulationOptions fields) as JSON; none: the defaults.
"""
import json
import sys

import numpy as np

import alexcore as ac
from bench_flight import card_a

REFERENCE = {"rtol": 1e-10, "atol_q": 1e-12, "atol_v": 1e-10}


def flown(flight, t, dl, dr, trim, meta, options):
    """The trajectory at these options and its sensor channels."""
    traj = flight.simulate(t, dl, dr, x0=trim, **options)
    return traj, np.asarray(ac.measure_trajectory(flight.description, traj.q, traj.v, traj.vdot, meta))


def largest_errors(run, ref) -> dict:
    (traj, y), (traj_ref, y_ref) = run, ref
    return {"position_m": np.abs(traj.q[:, :3] - traj_ref.q[:, :3]).max(),
            "coordinates": np.abs(traj.q[:, 3:] - traj_ref.q[:, 3:]).max(),
            "v": np.abs(traj.v - traj_ref.v).max(),
            "vdot": np.abs(traj.vdot - traj_ref.vdot).max(),
            "channels": (np.abs(y - y_ref).max(axis=0) / np.maximum(np.abs(y_ref).max(axis=0), 1e-12)).max()}


def main():
    plan = card_a()
    ref = flown(*plan, REFERENCE)
    print(f"reference {REFERENCE}: {ref[0].stats.steps} steps")
    for options in [json.loads(a) for a in sys.argv[1:]] or [{}]:
        run = flown(*plan, options)
        s = run[0].stats
        errors = "  ".join(f"{k} {v:.1e}" for k, v in largest_errors(run, ref).items())
        print(f"{options}: {s.steps} steps, {s.residual_evals} residuals, {s.jacobian_evals} matrices, "
              f"{s.error_test_fails} error-test / {s.nonlinear_fails} Newton failures, {s.wall_s:.3f} s | {errors}")


if __name__ == "__main__":
    main()
