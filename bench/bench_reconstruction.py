"""Benchmark: flight-path reconstruction of one 120 s record (6001 samples at 50 Hz).

Times, in one run, on the same record:
  core      alexcore's EKF forward pass + RTS smoother (C++, 19 error states),
  full      alexcore.reconstruct() including reading the CSV and the statistics,
  baseline  a plain numpy loop doing only the filter's prediction step (strapdown
            state propagation and the 19x19 covariance propagation F P F^T + Q),
            without any measurement update or smoother: less work than the core does.
Prints the wall times (median of repeats) and the ratio baseline / core.

    PYTHONPATH=python python3 bench/bench_reconstruction.py [RECORD.csv]
"""
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import alexcore as ac
from alexcore import reconstruction as rec


def skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def exp3(w):
    th = np.linalg.norm(w)
    K = skew(w)
    if th < 1e-9:
        return np.eye(3) + K
    return np.eye(3) + np.sin(th) / th * K + (1 - np.cos(th)) / th**2 * K @ K


def numpy_prediction(dt, gyro, accel, attitude0, p0, v0, sigma_g=0.005, sigma_a=0.05):
    n, ns = len(gyro), 19
    g = np.array([0.0, 0.0, 9.81])
    c, s = np.cos(attitude0), np.sin(attitude0)
    R = (np.array([[c[2], -s[2], 0], [s[2], c[2], 0], [0, 0, 1]])
         @ np.array([[c[1], 0, s[1]], [0, 1, 0], [-s[1], 0, c[1]]])
         @ np.array([[1, 0, 0], [0, c[0], -s[0]], [0, s[0], c[0]]]))
    p, v, P = p0.copy(), v0.copy(), np.eye(ns)
    Q = np.zeros((ns, ns))
    Q[3:6, 3:6] = np.eye(3) * (sigma_a * dt) ** 2
    Q[6:9, 6:9] = np.eye(3) * (sigma_g * dt) ** 2
    out = np.empty((n, 3))
    for k in range(1, n):
        w, f = 0.5 * (gyro[k - 1] + gyro[k]), 0.5 * (accel[k - 1] + accel[k])
        a = R @ f + g
        p = p + v * dt + 0.5 * a * dt * dt
        v = v + a * dt
        dR = exp3(w * dt)
        F = np.eye(ns)
        F[0:3, 3:6] = np.eye(3) * dt
        F[3:6, 6:9] = -R @ skew(f) * dt
        F[3:6, 12:15] = -R * dt
        F[6:9, 6:9] = dR.T
        F[6:9, 9:12] = -np.eye(3) * dt
        R = R @ dR
        P = F @ P @ F.T + Q
        out[k] = p
    return out


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    shared = Path(os.environ.get("ALEXCORE_SHARED", Path(__file__).resolve().parents[2] / "shared"))
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else shared / "flight-data/dev/dev_steady_wind_train.csv"
    frame, meta = rec._read_record(path)
    t, dt, data = rec._measurements(frame, meta, str(path))
    arrays = {k: data[list(cols)].to_numpy(float) for k, cols in rec.CHANNELS.items()}
    opts = rec.reconstruction_options(meta.get("noise_std"))
    print(f"record {path.name}: {len(t)} samples, {t[-1] - t[0]:.0f} s at {1 / dt:.0f} Hz", file=sys.stderr)

    def core():
        ac.reconstruct_flight_path(dt, arrays["gyro"], arrays["accel"], arrays["attitude"],
                                   arrays["position"], arrays["velocity"], opts)

    t_core = median_time(core, 5)
    t_full = median_time(lambda: ac.reconstruct(path), 3)
    t_base = median_time(lambda: numpy_prediction(dt, arrays["gyro"], arrays["accel"], arrays["attitude"][0],
                                                  arrays["position"][0], arrays["velocity"][0]), 1)
    print(f"core (C++ EKF + RTS)                 {t_core * 1e3:8.1f} ms")
    print(f"full alexcore.reconstruct()          {t_full * 1e3:8.1f} ms")
    print(f"baseline numpy prediction-only loop  {t_base * 1e3:8.1f} ms")
    print(f"ratio baseline / core                {t_base / t_core:8.1f} x")


if __name__ == "__main__":
    main()
