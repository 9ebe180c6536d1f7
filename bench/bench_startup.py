"""Start-up cost of the command line: a whole-process `alexcore simulate --inputs RECORD`
of a 120 s flight against a bare `python3 -c 'import numpy, pandas'`, measured in the same
run (issue 17's target: at most 0.6 s slower), and `import alexcore` alone.

    ALEXCORE_SHARED=../shared PYTHONPATH=python python3 bench/bench_startup.py [--repeats 7]

Each command runs as a fresh process of this interpreter; the medians of the repeats'
wall and CPU times are reported. Results: docs/install.md.
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 0.6


def run_times(argv, repeats: int) -> tuple[float, float]:
    """Median wall and CPU (user + system) time [s] of running argv; the first run warms the
    file cache and is dropped. CPU time is the figure to compare on a busy machine: other
    processes stretch the wall time, not the work."""
    wall, cpu = [], []
    for _ in range(repeats + 1):
        t0 = time.perf_counter()
        child = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _, status, usage = os.wait4(child.pid, 0)
        wall.append(time.perf_counter() - t0)
        cpu.append(usage.ru_utime + usage.ru_stime)
        if status != 0:
            raise SystemExit(f"{' '.join(argv)} failed (status {status})")
    return statistics.median(wall[1:]), statistics.median(cpu[1:])


def main() -> int:
    shared = Path(os.environ.get("ALEXCORE_SHARED", Path(__file__).resolve().parents[2] / "shared"))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--record", default=str(shared / "flight-data/dev/dev_nominal_train"),
                    help="the record whose strokes are flown (default: the dev set's 120 s nominal flight)")
    ap.add_argument("--repeats", type=int, default=7, help="runs per command (median; default 7)")
    args = ap.parse_args()
    py = sys.executable
    with tempfile.TemporaryDirectory() as tmp:
        rows = {
            "python3 -c 'import numpy, pandas'": run_times([py, "-c", "import numpy, pandas"], args.repeats),
            "python3 -c 'import alexcore'": run_times([py, "-c", "import alexcore"], args.repeats),
            "alexcore simulate --inputs RECORD": run_times([py, "-m", "alexcore.cli", "simulate", "--inputs",
                                                            args.record, "--out", str(Path(tmp) / "sim")], args.repeats),
        }
    print(f"{'':<36} {'wall':>8} {'cpu':>8}   (median of {args.repeats})")
    for what, (wall, cpu) in rows.items():
        print(f"{what:<36} {wall:7.3f}s {cpu:7.3f}s")
    base, sim = rows["python3 -c 'import numpy, pandas'"], rows["alexcore simulate --inputs RECORD"]
    for k, kind in enumerate(("wall", "cpu")):
        d = sim[k] - base[k]
        print(f"simulate - import numpy, pandas ({kind}): {d:+.3f} s, ratio {sim[k] / base[k]:.2f} "
              f"(target <= {TARGET_S} s: {'met' if d <= TARGET_S else 'missed'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
