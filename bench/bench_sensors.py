"""Benchmark: the noise-free sensor model over one 120 s record (6001 samples at 50 Hz).

Times, in one run, on the same states of the ALEX tree (around the design
configuration, as in tests/test_sensors.py):
  core      alexcore.measure_trajectory (C++: kinematics, sensors, camera; the
            Gauss-Newton PnP when the true camera differs from the calibrated one),
  baseline  the same formulas in Python: alexcore's kinematics bindings per
            sample, numpy, and OpenCV's PnP (tests/reference_sensors.py, which
            the tests check the core against).
For the nominal cameras and for a misaligned camera (the PnP path). Prints the
wall times (median of repeats), the ratio baseline / core and the largest
difference between the two.

    PYTHONPATH=python:tests python3 bench/bench_sensors.py [N]
"""
import sys
from pathlib import Path

import numpy as np

import alexcore as ac

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import reference_sensors as reference  # noqa: E402
from bench_reconstruction import median_time  # noqa: E402  (this script's folder is on sys.path)
from test_sensors import random_states  # noqa: E402


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 6001
    desc, meta = ac.alex_model_description(), ac.record_meta_template()
    Q, V, A = random_states(desc.model, np.random.default_rng(1), n, spread=0.05)
    print(f"{n} samples of the ALEX tree (nq = {desc.model.nq}, nv = {desc.model.nv})", file=sys.stderr)
    for label, effects in [("nominal camera", []), ("misaligned camera (PnP)", ["camera_misalignment"])]:
        cfg = ac.sensor_config(desc, meta, effects)
        t_core, core = median_time(lambda: ac._core.measure_trajectory(desc.model, cfg, Q, V, A), 5)
        print(f"{label}: baseline (Python loop) ...", file=sys.stderr)
        t_base, base = median_time(lambda: reference.measure_trajectory(desc.model, cfg, Q, V, A), 1)
        ok = np.isfinite(core).all(axis=1)
        diff = np.nanmax(np.abs(core[ok] - base[ok]))
        print(f"{label}")
        print(f"  core (C++ measure_trajectory)  {t_core * 1e3:9.2f} ms  ({t_core / n * 1e6:.2f} us per sample)")
        print(f"  baseline (Python + OpenCV)     {t_base * 1e3:9.2f} ms  ({t_base / n * 1e6:.1f} us per sample)")
        print(f"  ratio baseline / core          {t_base / t_core:9.1f} x")
        print(f"  largest difference             {diff:.2e} (channels in their units; {ok.sum()} of {n} samples with video)")


if __name__ == "__main__":
    main()
