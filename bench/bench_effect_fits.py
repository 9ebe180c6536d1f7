"""The lateral fit on the independent dev pairs once their effect is in the model (issue 18, item 1).

    PYTHONPATH=python python3 bench/bench_effect_fits.py [--pairs actuator_lag,...] [--free F0_ctrl,...]
                                                       [--json FILE]

For each pair of ../shared/flight-data/dev (or $ALEXCORE_SHARED) with an effect of the library,
the effect is first fitted as the diagnosis fits it (data/diagnosis.toml [candidates.NAME]:
its params, start values, bounds and fixed values, with the nominal_parameters, R at the records'
noise, on the diagnosis' channels); then the training record is fitted by output error with
the 13 lateral and the --free parameters (default: the three the structure check selects on
the nominal pair, docs/estimation.md), the effect in the model at its fitted values. Prints per pair the lateral errors in
(corrected) std against the record's .truth.json, and the effect's fitted parameters beside
their truth where the truth names them the same way.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from alexcore.diagnosis.candidates import _fixed, effect_specs, refit
from alexcore.diagnosis.settings import CONFIG
from alexcore.fitting.flight_fit import fit_records

SHARED = Path(os.environ.get("ALEXCORE_SHARED", Path(__file__).resolve().parents[2] / "shared"))
PAIRS = {name: [name] for name in CONFIG["candidates"] if name != "turbulence"}
PAIRS["turbulence"] = []            # output error alone: the gusts are not a deterministic effect
PAIRS["two_effects"] = ["steady_wind", "line_elasticity"]


def fit_pair(pair: str, effects: list[str], free: list[str], dev: Path) -> dict:
    truth = json.loads((dev / f"dev_{pair}_train.truth.json").read_text())
    lateral = truth["derived"]["lateral_parameters"]
    effect_params = [k for e in effects for k in CONFIG["candidates"][e]["params"]]
    t0 = time.perf_counter()
    records, first, start = [dev / f"dev_{pair}_train"], None, {}
    if effects:   # the effect as the diagnosis refits it: with its nominal parameters, on its channels
        first = refit(effects[-1], effects[:-1], records, [], {}, CONFIG["channels"], None)
        start = {**_fixed(effects), **first["fitted"]}
    # Then the lateral fit with the effect in the model at those values (fitted beside the lateral
    # ones on the fit's channels, a wind or the lens is not observable there and runs off).
    fit = fit_records(records, params=list(lateral) + list(free), effects=effect_specs(effects, start), start=start,
                      progress=False)
    est = fit.result.parameters
    z = {n: (est[n].value - truth["parameters"][n]) / est[n].std for n in lateral}
    true_effects = {f"{e['name']}.{k}": v for e in truth["effects"] for k, v in e.get("params", {}).items()}
    return {"pair": pair, "effects": effects, "wall_s": time.perf_counter() - t0,
            "lateral_z": z, "max_abs_z": max(abs(v) for v in z.values()),
            "within_3": sum(abs(v) <= 3 for v in z.values()),
            "effect_params": {n: {"value": first["fitted"][n], "std": first["std"][n],
                                  "truth": true_effects.get(n)} for n in effect_params},
            "free": {n: {"value": est[n].value, "std": est[n].std, "truth": truth["parameters"].get(n)}
                     for n in free}}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--pairs", default=",".join(PAIRS), help="comma-separated pairs (default: all)")
    p.add_argument("--free", default="F0_ctrl,stiff_riser_x,CdS_load",
                   help="parameters fitted beside the lateral ones ('' for none)")
    p.add_argument("--json", type=Path, help="write the results here")
    args = p.parse_args(argv)
    dev = SHARED / "flight-data" / "dev"
    free = [s for s in args.free.split(",") if s]
    rows = []
    for pair in args.pairs.split(","):
        if pair not in PAIRS:
            raise SystemExit(f"unknown pair {pair!r} (known: {', '.join(PAIRS)})")
        print(f"fitting {pair} ...", file=sys.stderr, flush=True)
        r = fit_pair(pair, PAIRS[pair], free, dev)
        rows.append(r)
        worst = max(r["lateral_z"], key=lambda n: abs(r["lateral_z"][n]))
        eff = ", ".join(f"{n.split('.', 1)[1]} {v['value']:.4g}±{v['std']:.2g}"
                        + (f" (truth {v['truth']:g})" if v["truth"] is not None else "")
                        for n, v in r["effect_params"].items())
        print(f"{pair:22s} within 3 std: {r['within_3']:2d}/13  max |z| {r['max_abs_z']:5.2f} ({worst})  "
              f"rms z {np.sqrt(np.mean(np.square(list(r['lateral_z'].values())))):4.2f}  {eff}  [{r['wall_s']:.0f} s]",
              flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
