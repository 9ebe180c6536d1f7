"""One diagnosis with all ten candidates (the default effect list) on the 120 s dev_actuator_lag
train/hold-out pair: wall time with the candidate refits one at a time (max_workers=1; each
fit's finite differences on two threads) and in parallel (one process per core, one
finite-difference thread each), their ratio, and each candidate's refit time. The load average
is printed too: on a shared machine the times say little without it.
    PYTHONPATH=python python3 bench/bench_diagnosis.py
"""
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from alexcore.diagnosis import diagnose  # noqa: E402
from conftest import SHARED  # noqa: E402

PAIR = SHARED / "flight-data/dev/dev_actuator_lag"
TARGET_S = 60.0


def timed(max_workers):
    t0 = time.perf_counter()
    report = diagnose([f"{PAIR}_train"], [f"{PAIR}_holdout"], max_workers=max_workers, progress=False)
    return time.perf_counter() - t0, report


def main():
    cores = os.cpu_count()
    print(f"load average before: {os.getloadavg()[0]:.1f} ({cores} cores)")
    serial, rs = timed(1)
    print(f"serial (1 worker): {serial:.1f} s wall, verdict {rs['verdict']['effect']}")
    parallel, rp = timed(None)
    print(f"parallel ({cores} workers): {parallel:.1f} s wall, verdict {rp['verdict']['effect']}")
    print(f"ratio serial/parallel: {serial / parallel:.2f}")
    times = {c["effect"]: c.get("wall_s") for c in rp["candidates"]}
    for c in rs["candidates"]:
        if c.get("wall_s") is not None:
            print(f"  {c['effect']:<24} refit {c['wall_s']:5.1f} s serial, {times[c['effect']]:5.1f} s in parallel")
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    print(f"target < {TARGET_S:.0f} s: {'met' if parallel < TARGET_S else 'NOT met'} ({parallel:.1f} s)")


if __name__ == "__main__":
    main()
