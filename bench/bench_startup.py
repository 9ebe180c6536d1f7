"""Start-up cost of the command line: a whole-process `alexcore simulate --inputs RECORD`
of a 120 s flight against a bare `python3 -c 'import numpy, pandas'`, measured in the same
run (issue 17's target: at most 0.6 s slower), and `import alexcore` alone.

    ALEXCORE_SHARED=../shared PYTHONPATH=python python3 bench/bench_startup.py [--repeats 7]

Each command runs as a fresh process of this interpreter; the median wall time of the
repeats is reported. Results: docs/install.md.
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


def wall(argv, repeats: int) -> float:
    """Median wall time [s] of running argv (the first run warms the file cache and is dropped)."""
    times = []
    for _ in range(repeats + 1):
        t0 = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
    return statistics.median(times[1:])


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
            "python3 -c 'import numpy, pandas'": wall([py, "-c", "import numpy, pandas"], args.repeats),
            "python3 -c 'import alexcore'": wall([py, "-c", "import alexcore"], args.repeats),
            "alexcore simulate --inputs RECORD": wall([py, "-m", "alexcore.cli", "simulate", "--inputs", args.record,
                                                       "--out", str(Path(tmp) / "sim")], args.repeats),
        }
    for what, s in rows.items():
        print(f"{what:<36} {s:6.3f} s  (median of {args.repeats})")
    base, sim = rows["python3 -c 'import numpy, pandas'"], rows["alexcore simulate --inputs RECORD"]
    print(f"simulate - import numpy, pandas: {sim - base:+.3f} s (ratio {sim / base:.2f}; target <= {TARGET_S} s: "
          f"{'met' if sim - base <= TARGET_S else 'missed'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
