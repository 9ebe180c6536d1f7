"""Filter error against output error on a turbulent record with a known truth (issue 18, item 5).

    PYTHONPATH=python python3 bench/bench_filter_error.py [--record dev_turbulence_train]
                                                         [--free F0_ctrl,...] [--json FILE]

Fits the record (default: the independent dev turbulence pair's training record of
../shared/flight-data/dev, or $ALEXCORE_SHARED) with `fit_records_filter_error`: the lateral
parameters and the --free ones (default none; the structure check's three are F0_ctrl,
stiff_riser_x, CdS_load), output error first (its start), then filter error. Prints per parameter
the truth, both estimates with their (corrected) std and errors in std, the filter error's plain
Cramer-Rao std, and the gust intensities and wall time: the tables of docs/estimation.md,
"Turbulent records".
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from alexcore.fitting.flight_filter_fit import fit_records_filter_error

SHARED = Path(os.environ.get("ALEXCORE_SHARED", Path(__file__).resolve().parents[2] / "shared"))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--record", default="dev_turbulence_train", help="record stem in the dev directory")
    p.add_argument("--free", default="", help="parameters fitted beside the lateral ones")
    p.add_argument("--json", type=Path, help="write fit.json here")
    args = p.parse_args(argv)
    dev = SHARED / "flight-data" / "dev"
    truth = json.loads((dev / f"{args.record}.truth.json").read_text())["parameters"]
    t0 = time.time()
    fit = fit_records_filter_error([dev / args.record], params=["lateral"] + [s for s in args.free.split(",") if s])
    wall = time.time() - t0
    oe = fit.output_error.result.parameters
    print(f"{'parameter':14s} {'truth':>9s} | {'OE':>9s} {'std':>8s} {'err/std':>7s} | "
          f"{'FEM':>9s} {'std':>8s} {'plain':>8s} {'err/std':>7s}")
    for n, e in fit.result.parameters.items():
        o, v = oe[n], float(truth[n])
        print(f"{n:14s} {v:9.4f} | {o.value:9.4f} {o.std:8.4f} {(o.value - v) / o.std:7.2f} | "
              f"{e.value:9.4f} {e.std:8.4f} {e.cramer_rao_std:8.4f} {(e.value - v) / e.std:7.2f}")
    js = fit.to_json()
    print("gusts: " + ", ".join(f"{k} {v['value']:.3g}" for k, v in js["process_noise"].items())
          + f"; {fit.result.iterations} iterations; {wall:.0f} s")
    for w in fit.result.warnings:
        print("warning:", w)
    if args.json:
        args.json.write_text(json.dumps(js, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
