"""Whole `alexcore diagnose` processes on the independent dev pairs, all candidates (the default
effect list), refits on every available core: one step on dev_actuator_lag (targets < 30 s, issue
14, and < 15 s, issue 15) and the stepwise selection on dev_two_effects (target < 60 s, issue 14).
Prints each wall time, its steps, the candidates' refit times and the load average (on a shared
machine the times say little without it).
    PYTHONPATH=python python3 bench/bench_diagnosis.py
"""
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from conftest import SHARED  # noqa: E402

DEV = SHARED / "flight-data/dev"
RUNS = [("actuator_lag", ["--max-steps", "1"], (30.0, 15.0)), ("two_effects", [], (60.0,))]


def timed(pair, extra):
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        run = subprocess.run([sys.executable, "-m", "alexcore.cli", "diagnose", "--train", str(DEV / f"dev_{pair}_train"),
                              "--holdout", str(DEV / f"dev_{pair}_holdout"), "--out", d, *extra],
                             capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if run.returncode:
            raise SystemExit(f"alexcore diagnose failed on {pair}:\n{run.stderr}")
        return wall, json.loads((Path(d) / "diagnosis.json").read_text())


def main():
    print(f"load average before: {os.getloadavg()[0]:.1f} ({len(os.sched_getaffinity(0))} cores)")
    for pair, extra, targets in RUNS:
        wall, report = timed(pair, extra)
        v = report["verdict"]
        print(f"{pair} {' '.join(extra) or '(stepwise)'}: {wall:.1f} s whole process, {len(report['steps'])} step(s), "
              f"verdict {', '.join(e['effect'] for e in v['effects']) or 'none'}"
              f"{' (unexplained)' if v['unexplained'] else ''}")
        for s in report["steps"]:
            refits = ", ".join(f"{c['effect']} {c['wall_s']:.1f}" for c in s["candidates"] if c.get("wall_s"))
            print(f"  step {s['step']} ({s['effect']}): refits [s] {refits}")
        for limit in targets:
            print(f"  target < {limit:.0f} s: {'met' if wall < limit else 'NOT met'}")
    print(f"load average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
