"""Benchmark: flight-path reconstruction of one 120 s record (6001 samples at 50 Hz).

Times, in one run, on the same record:
  core      alexcore's EKF forward pass + RTS smoother (C++, 19 error states),
  full      alexcore.reconstruct(): reading the CSV, the core, the statistics,
  baseline  the same filter and smoother in numpy + scipy Rotation
            (tests/reference_reconstruction.py, which the tests check the core
            against), on the same arrays with the same options.
Prints the wall times (median of repeats), the ratio baseline / core, and the
largest difference between the two results.

    PYTHONPATH=python:tests python3 bench/bench_reconstruction.py [RECORD.csv]
"""
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import alexcore as ac
from alexcore.reconstruction import flight_path as rec

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import reference_reconstruction as reference  # noqa: E402


def median_time(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main():
    shared = Path(os.environ.get("ALEXCORE_SHARED", Path(__file__).resolve().parents[2] / "shared"))
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else shared / "flight-data/dev/dev_steady_wind_train.csv"
    frame, meta = rec._read_record(path)
    t, dt, data = rec._measurements(frame, meta, str(path))
    arrays = [data[list(cols)].to_numpy(float) for cols in rec.CHANNELS.values()]
    opts = rec.reconstruction_options(meta.get("noise_std"))
    print(f"record {path.name}: {len(t)} samples, {t[-1] - t[0]:.0f} s at {1 / dt:.0f} Hz", file=sys.stderr)

    t_core, core = median_time(lambda: ac.reconstruct_flight_path(dt, *arrays, opts), 5)
    t_full, _ = median_time(lambda: ac.reconstruct(path), 3)
    print("baseline: numpy filter (a few seconds) ...", file=sys.stderr)
    t_base, (states, _) = median_time(lambda: reference.reconstruct(dt, *arrays, opts), 1)
    diff = np.abs(core.state - states).max(axis=0)
    print(f"core (C++ EKF + RTS)            {t_core * 1e3:9.1f} ms  ({t_core / len(t) * 1e6:.1f} us per sample)")
    print(f"full alexcore.reconstruct()     {t_full * 1e3:9.1f} ms")
    print(f"baseline numpy EKF + RTS        {t_base * 1e3:9.1f} ms")
    print(f"ratio baseline / core           {t_base / t_core:9.1f} x")
    print(f"largest state difference        {diff.max():.2e} ({core.state_names[int(diff.argmax())]})")


if __name__ == "__main__":
    main()
