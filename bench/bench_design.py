"""A designed card against the reference card: records flown with each (alexcore simulate, one
per seed), the lateral group fitted on each record alone; the largest relative std
(std / |truth|) of the fit, how many estimates lie within 2 and 3 std of the truth, and the ratio
designed / reference. Issue 18's target: the largest lateral std <= 0.5x the standard card's.

    PYTHONPATH=python python3 bench/bench_design.py CARD.toml [--reference A] [--seeds 5]

Results: docs/cards.md.
"""
import argparse
import sys
import time

import numpy as np


def fly_and_fit(card, seeds, params):
    from alexcore.fitting.flight_fit import fit_records
    from alexcore.records.synthetic import simulate_record
    worst, z = [], []
    for seed in seeds:
        record, truth = simulate_record(card, seed=seed, progress=None)
        fit = fit_records([record], params=params, progress=False)
        ps, tv = fit.result.parameters, truth["parameters"]
        worst.append(max(e.std / abs(tv[n]) for n, e in ps.items()))
        z += [(e.value - tv[n]) / e.std for n, e in ps.items()]
    return np.array(worst), np.array(z)


def main() -> int:
    from alexcore.records.cards import load_card
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("card", help="the designed card file")
    ap.add_argument("--reference", default="A", help="the card to compare with (default A)")
    ap.add_argument("--seeds", type=int, default=5, help="records per card (default 5)")
    ap.add_argument("--params", default="lateral")
    args = ap.parse_args()
    designed = load_card(args.card)
    reference = load_card(args.reference).for_duration(designed.duration_s)
    rows = {}
    for label, card in ((f"reference {args.reference}", reference), (f"designed {designed.name}", designed)):
        started = time.perf_counter()
        rows[label] = fly_and_fit(card, range(101, 101 + args.seeds), args.params)
        print(f"[design] {label}: {args.seeds} records flown and fitted in {time.perf_counter() - started:.0f} s",
              file=sys.stderr, flush=True)
    print(f"{args.seeds} seeds, {designed.duration_s:.0f} s cards, parameters {args.params}")
    for label, (worst, z) in rows.items():
        print(f"  {label:<22} largest std/|truth| median {np.median(worst):.4g} (range {worst.min():.4g}-{worst.max():.4g}); "
              f"within 2 std {100 * np.mean(np.abs(z) <= 2):.1f} %, within 3 std {100 * np.mean(np.abs(z) <= 3):.1f} %")
    (ref, _), (ours, _) = rows.values()
    print(f"  ratio designed / reference of the largest relative std (medians): {np.median(ours) / np.median(ref):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
