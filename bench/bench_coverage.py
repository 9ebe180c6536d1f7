"""Coverage of the fit's error bars: the fraction of estimates within +-2 std of the truth, for the
plain Cramer-Rao std and the std corrected for coloured residuals (the one fit.json's "std"
gives), over alexcore-simulated records (one per seed) and over independent records that carry
their truth (../shared/flight-data/dev nominal pairs by default). Issue 18's target: 90-98 %.

    ALEXCORE_SHARED=../shared PYTHONPATH=python python3 bench/bench_coverage.py [--seeds 20] [--card A]

Each seed: `simulate_record(card, seed)` without effects, then the lateral output-error fit of
that record alone, from the model's nominal values. Each independent record is fitted twice: the
lateral group alone, and with --free beside it (the parameters through which the structure check
finds the two simulators to differ). Results: docs/estimation.md.
"""
import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np


def coverage_row(errors_over_std: np.ndarray) -> str:
    inside = np.abs(errors_over_std) <= 2.0
    return f"{100 * inside.mean():5.1f} % inside 2 std, max |error| {np.abs(errors_over_std).max():.2f} std"


def fit_errors(fit, truth: dict, names=None) -> tuple[np.ndarray, np.ndarray]:
    """(error / std, error / Cramer-Rao std) per fitted parameter (or per one of names)."""
    ps = fit.result.parameters
    names = list(ps) if names is None else names
    e = np.array([ps[n].value - truth[n] for n in names])
    return e / np.array([ps[n].std for n in names]), e / np.array([ps[n].cramer_rao_std for n in names])


def main() -> int:
    from alexcore.fitting.flight_fit import fit_records
    from alexcore.mechanics.flight import Flight
    from alexcore.records.synthetic import simulate_record

    shared = Path(os.environ.get("ALEXCORE_SHARED", Path(__file__).resolve().parents[2] / "shared"))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20, help="simulated records (default 20)")
    ap.add_argument("--card", default="A", help="maneuver card flown (default A)")
    ap.add_argument("--independent", nargs="*", default=["dev_nominal_train", "dev_nominal_holdout"],
                    help="records of ../shared/flight-data/dev with a .truth.json (default: the nominal pair)")
    ap.add_argument("--free", default="F0_ctrl,stiff_riser_x,CdS_load",
                    help="parameters freed beside the lateral group in a second fit of each independent record "
                         "(default: the structure check's choice on the nominal pair; '' for none); the coverage "
                         "counts the lateral parameters only")
    args = ap.parse_args()

    corrected, plain = [], []
    started = time.perf_counter()
    for seed in range(args.seeds):
        record, truth = simulate_record(args.card, seed=seed + 1, name=f"coverage_{seed + 1}", progress=None)
        c, p = fit_errors(fit_records([record], progress=False), truth["parameters"])
        corrected.append(c)
        plain.append(p)
        print(f"[coverage] seed {seed + 1:3d}/{args.seeds}: {np.mean(np.abs(c) <= 2):.2f} within 2 std "
              f"({np.mean(np.abs(p) <= 2):.2f} with the plain bounds), {time.perf_counter() - started:.0f} s",
              file=sys.stderr, flush=True)
    print(f"alexcore-simulated records, card {args.card}, {args.seeds} seeds, "
          f"{len(corrected[0]) if corrected else 0} lateral parameters each:")
    if corrected:
        print(f"  corrected std   (fit.json std):            {coverage_row(np.concatenate(corrected))}")
        print(f"  plain Cramer-Rao (fit.json cramer_rao_std): {coverage_row(np.concatenate(plain))}")
    free = [n for n in args.free.split(",") if n]
    lateral = Flight.build().description.groups["lateral"]
    for name in args.independent:
        base = shared / "flight-data" / "dev" / name
        truth = json.loads(Path(f"{base}.truth.json").read_text())["parameters"]
        for extra in [[]] + ([free] if free else []):
            fit = fit_records([base], params=["lateral"] + extra, progress=False)
            c, p = fit_errors(fit, truth, lateral)
            print(f"independent {name}" + (f", with {', '.join(extra)} freed:" if extra else ":"))
            print(f"  corrected std:    {coverage_row(c)}")
            print(f"  plain Cramer-Rao: {coverage_row(p)}")
            print("  " + " ".join(f"{n} {v:+.1f}" for n, v in zip(lateral, c)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
