"""The injected-effect harness: the diagnosis judges train/hold-out pairs blind (never told the
effect) and the harness compares its verdict with what made the pair, as confusion matrices.

Pairs come from
  * a directory of records made elsewhere (`--dir`, e.g. ../shared/flight-data/dev: every
    NAME_train / NAME_holdout with NAME_holdout.truth.json), judged first;
  * alexcore itself (`--magnitudes`, `--seeds`): every effect of bench/injected_effects.toml at its
    magnitudes, flown on cards A (training) and B (hold-out);
  * structural errors that no candidate models (`--structural`): alexcore flown with a changed
    model parameter (canopy mass, line length, rigging angle, Cm0), where the honest verdict is
    `unexplained` and no effect.
`--withheld` judges every effect pair once more with its true effects removed from the
candidates: again the honest verdict is `unexplained`; a named effect is a false attribution.

    PYTHONPATH=python python3 bench/bench_injected.py [--dir DIR] [--seeds 0] [--magnitudes small,large]
        [--pairs NAME,...] [--structural] [--withheld] [--effects ID,...] [--scheduler ADDRESS] [--out DIR]
"""
import argparse
import json
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import alexcore as ac
from alexcore.atomic import atomic_outputs
from alexcore.diagnosis import ALL_EFFECTS, diagnose
from alexcore.mechanics.model import DATA_DIR

CONFIG = tomllib.loads((Path(__file__).with_name("injected_effects.toml")).read_text())


def directory_pairs(d: Path):
    """(label, truth effects, train stem, hold-out stem) of every pair in d."""
    out = []
    for train in sorted(d.glob("*_train.csv")):
        stem = train.name[:-len("_train.csv")]
        holdout = d / f"{stem}_holdout"
        truth = d / f"{stem}_holdout.truth.json"
        if holdout.with_suffix(".csv").exists() and truth.exists():
            effects = [e["name"] for e in json.loads(truth.read_text()).get("effects", [])]
            out.append((stem, effects, d / f"{stem}_train", holdout))
    return out


def structural_model(change: dict) -> dict:
    """The built-in model file (as TOML data) with one structural change."""
    raw = tomllib.loads((DATA_DIR / "alex.toml").read_text())
    kind = change["kind"]
    if kind == "body_mass":
        body = next(b for b in raw["body"] if b["name"] == change["body"])
        body["mass"] *= change["factor"]
    elif kind == "frame_origin_scale":   # the canopy frame further down the lines: longer lines
        frame = raw["frames"][change["frame"]]
        frame["origin"] = [change["factor"] * x for x in frame["origin"]]
    elif kind == "frame_rpy_offset_deg":
        frame = raw["frames"][change["frame"]]
        frame["rpy_deg"] = [a + b for a, b in zip(frame["rpy_deg"], change["offset"])]
    elif kind != "parameter":
        raise ValueError(f"unknown structural change kind '{kind}'")
    return raw


def fly(d: Path, spec=(), seed=0, params=None, model=None):
    paths = []
    for card, k, name in ((CONFIG["train_card"], 0, "train"), (CONFIG["holdout_card"], 1, "holdout")):
        rec, truth = ac.simulate_record(card, effects=spec, seed=1000 * seed + 2 * k + 1, name=name, progress=None,
                                        params=params, model_file=model)
        ac.write_simulation(rec, truth, d / name)
        paths.append(d / name)
    return paths


def withheld_verdict(rep, truth):
    """The verdict with the true effects withheld, when the full run already holds it: the steps
    are deterministic (the bootstrap draws are seeded by candidate and step, not by the list), so
    if no other candidate was admissible at step 1, the selection without the true effects ends
    there with no effect and the baseline's gap. None: it must be run."""
    first = rep["steps"][0]["candidates"] if rep["steps"] else rep["candidates"]
    others = [c for c in first if c["effect"] not in truth and c["significant"] and c.get("plausible", True)]
    if others or not {c["effect"] for c in first} >= set(ALL_EFFECTS) - set(truth):
        return None
    gap = rep["noise_floor"]["baseline_gap"]
    return {"effects": [], "unexplained": gap["significant"], "shrink": 0.0, "remaining_gap": gap}


def judge(label, source, truth, train, holdout, candidates, a, mode, derived_from=None):
    rep = derived_from or diagnose([train], [holdout], effects=candidates, progress=False, scheduler=a.scheduler).report
    v = withheld_verdict(rep, truth) if derived_from else rep["verdict"]
    named = [e["effect"] for e in v["effects"]]
    if mode == "all":
        correct = sorted(named) == sorted(truth) and (bool(truth) or not v["unexplained"])
    else:   # withheld or structural: nothing to name, the gap must be reported
        correct = not named and v["unexplained"]
    row = {"pair": label, "source": source, "mode": mode, "truth": truth, "verdict": named,
           "unexplained": v["unexplained"], "shrink": v["shrink"], "remaining_ratio": v["remaining_gap"]["ratio"],
           "baseline_cost": rep["baseline"]["holdout_cost"], "correct": bool(correct),
           "false_attributions": [n for n in named if n not in truth],
           "where": [c["name"] for c in (v.get("where") or rep["where"])["channels"][:3]],
           "wall_s": 0.0 if derived_from else rep["wall_s"], "derived": derived_from is not None}
    row["report"] = rep
    took = "derived from the full run" if derived_from else f"{row['wall_s']:.0f} s"
    print(f"[{mode}] {label} ({source}): truth {'+'.join(truth) or 'none'}, verdict {'+'.join(named) or 'none'}"
          f"{' unexplained' if v['unexplained'] else ''}, shrink {v['shrink']:.3f}, remaining "
          f"{row['remaining_ratio']:.3f} x floor, where {', '.join(row['where'])}: "
          f"{'ok' if correct else 'WRONG'} ({took})", file=sys.stderr, flush=True)
    return row


def table(rows, labels):
    head = "| pair | truth | " + " | ".join(labels) + " | null | unexplained |"
    lines = [head, "|" + "---|" * (len(labels) + 4)]
    for r in rows:
        cells = ["1" if n in r["verdict"] else "." for n in labels]
        null = "1" if not r["verdict"] and not r["unexplained"] else "."
        lines.append(f"| {r['pair']} | {'+'.join(r['truth']) or 'none'} | " + " | ".join(cells)
                     + f" | {null} | {'1' if r['unexplained'] else '.'} |")
    return "\n".join(lines)


def summarize(rows, a, wall_s, final):
    labels = list(ALL_EFFECTS)
    parts, summary = [], []
    for source, mode, title in (("independent", "all", "Independent pairs, all candidates"),
                                ("independent", "withheld", "Independent pairs, the true effects withheld"),
                                ("alexcore", "all", "alexcore's own pairs, all candidates"),
                                ("alexcore", "withheld", "alexcore's own pairs, the true effects withheld"),
                                ("alexcore", "structural", "Structural errors outside the library (alexcore)")):
        sel = [r for r in rows if r["source"] == source and r["mode"] == mode]
        if sel:
            parts.append(f"### {title}\n\n{table(sel, labels)}")
            summary.append(f"{title}: {sum(r['correct'] for r in sel)} of {len(sel)} as expected, "
                           f"{sum(len(r['false_attributions']) for r in sel)} false attribution(s)")
    if final:
        print("\n\n".join(parts))
        print("\n".join(summary))
    a.out.mkdir(parents=True, exist_ok=True)
    with atomic_outputs(a.out / "injected.json", a.out / "injected.md") as (js, md):
        js.write_text(json.dumps({"rows": [{k: v for k, v in r.items() if k != "report"} for r in rows], "summary": summary, "wall_s": wall_s, "complete": final}, indent=1))
        md.write_text("\n\n".join(parts) + "\n\n" + "\n".join(f"- {s}" for s in summary) + "\n")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dir", type=Path, help="a directory of NAME_train / NAME_holdout pairs with truth files")
    p.add_argument("--pairs", help="comma-separated NAMEs of --dir to judge (default: all)")
    p.add_argument("--seeds", type=int, default=0, help="alexcore-flown seeds per effect and magnitude")
    p.add_argument("--magnitudes", default="small,large")
    p.add_argument("--effects", default=",".join(ALL_EFFECTS), help="effects alexcore flies")
    p.add_argument("--structural", action="store_true", help="also fly the structural errors")
    p.add_argument("--withheld", action="store_true", help="also judge every effect pair without its true effects")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler for the refits")
    p.add_argument("--out", type=Path, default=Path("bench-injected"))
    a = p.parse_args(argv)
    rows, t0 = [], time.perf_counter()

    def run(label, source, truth, train, holdout):
        full = judge(label, source, truth, train, holdout, None, a, "all")
        rows.append(full)
        summarize(rows, a, time.perf_counter() - t0, False)
        if a.withheld and truth:
            rest = [e for e in ALL_EFFECTS if e not in truth]
            derived = full["report"] if withheld_verdict(full["report"], truth) else None
            rows.append(judge(label, source, truth, train, holdout, rest, a, "withheld", derived))
            summarize(rows, a, time.perf_counter() - t0, False)

    if a.dir:
        wanted = a.pairs.split(",") if a.pairs else None
        for label, truth, train, holdout in directory_pairs(a.dir):
            if wanted is None or label in wanted:
                run(label, "independent", truth, train, holdout)
    for seed in range(a.seeds):
        for m, mag in enumerate(a.magnitudes.split(",")):
            todo = [(None, {})] * (m == 0) + [(e, CONFIG[mag][e]) for e in a.effects.split(",") if e in CONFIG[mag]]
            for effect, params in todo:
                with tempfile.TemporaryDirectory() as d:
                    spec = [{"name": effect, "params": params}] if effect else []
                    train, holdout = fly(Path(d), spec, seed)
                    run(f"{effect or 'nominal'} ({mag}, seed {seed})", "alexcore", [effect] if effect else [],
                        train, holdout)
    if a.structural:
        for name, change in CONFIG["structural"].items():
            with tempfile.TemporaryDirectory() as d:
                params = {change["parameter"]: change["value"]} if change["kind"] == "parameter" else None
                train, holdout = fly(Path(d), (), 0, params=params, model=structural_model(change))
                rows.append(judge(name, "alexcore", [], train, holdout, None, a, "structural"))
                summarize(rows, a, time.perf_counter() - t0, False)
    summarize(rows, a, time.perf_counter() - t0, True)
    print(f"wrote {a.out}/injected.json, injected.md ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
