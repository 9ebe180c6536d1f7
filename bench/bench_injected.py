"""The injected-effect harness: alexcore flies every effect of the library at
two magnitudes (bench/injected_effects.toml) plus the nominal model, over
several seeds; the diagnosis judges each train/hold-out pair blind (it is
never told the effect) and the harness prints the confusion matrix (true
effect x verdict), the detection rate per magnitude and the false-alarm
rate (a verdict on a nominal pair), and writes them as JSON and Markdown.

    PYTHONPATH=python python3 bench/bench_injected.py [--seeds 2] [--effects ID,...]
        [--magnitudes small,large] [--candidates ID,...] [--out DIR]

Cost: one diagnosis per pair (all ten candidates by default); the README's
table comes from the full run.
"""
import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import alexcore as ac
from alexcore.atomic import atomic_outputs
from alexcore.diagnosis import ALL_EFFECTS, diagnose

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

CONFIG = tomllib.loads((Path(__file__).with_name("injected_effects.toml")).read_text())


def pairs(effects, magnitudes, seeds):
    """(true effect or None, magnitude, seed, effect spec) of every pair to fly."""
    out = [(None, "nominal", s, []) for s in range(seeds)]
    for e in effects:
        for m in magnitudes:
            out += [(e, m, s, [{"name": e, "params": CONFIG[m][e]}]) for s in range(seeds)]
    return out


def fly(spec, seed, d: Path):
    paths = []
    for card, k, name in ((CONFIG["train_card"], 0, "train"), (CONFIG["holdout_card"], 1, "holdout")):
        rec, truth = ac.simulate_record(card, effects=spec, seed=1000 * seed + 2 * k + 1, name=name, progress=None)
        ac.write_simulation(rec, truth, d / name)
        paths.append(d / name)
    return paths


def markdown(rows, labels, magnitudes):
    head = "| true \\ verdict | " + " | ".join(labels) + " |"
    lines = [head, "|" + "---|" * (len(labels) + 1)]
    for true in ["nominal"] + [r for r in dict.fromkeys(x["effect"] for x in rows if x["effect"])]:
        for m in (["nominal"] if true == "nominal" else magnitudes):
            sel = [x for x in rows if (x["effect"] or "nominal") == true and x["magnitude"] == m]
            if not sel:
                continue
            counts = [sum((x["verdict"] or "null") == v for x in sel) for v in labels]
            lines.append(f"| {true}{'' if true == 'nominal' else f' ({m})'} | " + " | ".join(
                str(c) if c else "." for c in counts) + " |")
    return "\n".join(lines)


def summarize(rows, a, effects, magnitudes, candidates, wall_s, final):
    """Confusion matrix, detection and false-alarm rates of the pairs so far, written whole after
    every pair (a long run leaves its partial result); printed at the end."""
    labels = list(dict.fromkeys((candidates or ALL_EFFECTS) + ["null"]))
    nominal = [x for x in rows if x["effect"] is None]
    false_alarm = sum(x["verdict"] is not None for x in nominal) / max(len(nominal), 1)
    def rate(e, m):   # None: not flown yet
        sel = [x for x in rows if x["effect"] == e and x["magnitude"] == m]
        return sum(x["verdict"] == e for x in sel) / len(sel) if sel else None
    detection = {m: {e: rate(e, m) for e in effects} for m in magnitudes}
    table = markdown(rows, labels, magnitudes)
    summary = [f"false-alarm rate (verdict on a nominal pair): {false_alarm:.2f} ({len(nominal)} pairs)"]
    summary += [f"detection rate, {m}: " + ", ".join(f"{e} {r:.2f}" for e, r in det.items() if r is not None)
                for m, det in detection.items()]
    if final:
        print(table)
        print("\n".join(summary))
    a.out.mkdir(parents=True, exist_ok=True)
    with atomic_outputs(a.out / "injected.json", a.out / "injected.md") as (js, md):
        js.write_text(json.dumps({"rows": rows, "false_alarm_rate": false_alarm, "detection_rate": detection,
                                  "seeds": a.seeds, "wall_s": wall_s, "complete": final}, indent=1))
        md.write_text(table + "\n\n" + "\n".join(f"- {s}" for s in summary) + "\n")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--effects", default=",".join(ALL_EFFECTS))
    p.add_argument("--magnitudes", default="small,large")
    p.add_argument("--candidates", default=None, help="candidates the diagnosis tests (default: all)")
    p.add_argument("--out", type=Path, default=Path("bench-injected"))
    a = p.parse_args(argv)
    effects = a.effects.split(",")
    magnitudes = a.magnitudes.split(",")
    candidates = a.candidates.split(",") if a.candidates else None
    todo = pairs(effects, magnitudes, a.seeds)
    rows, t0 = [], time.perf_counter()
    for k, (effect, mag, seed, spec) in enumerate(todo, 1):
        with tempfile.TemporaryDirectory() as d:
            train, holdout = fly(spec, seed, Path(d))
            rep = diagnose([train], [holdout], effects=candidates, progress=False)
        v = rep["verdict"]
        rows.append({"effect": effect, "magnitude": mag, "seed": seed, "verdict": v["effect"], "shrink": v["shrink"],
                     "baseline_cost": rep["baseline"]["holdout_cost"], "wall_s": rep["wall_s"]})
        print(f"[{k}/{len(todo)}] {effect or 'nominal'} ({mag}, seed {seed}): verdict {v['effect']}, "
              f"shrink {v['shrink']:.3f}, baseline cost {rep['baseline']['holdout_cost']:.2f} "
              f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
        summarize(rows, a, effects, magnitudes, candidates, time.perf_counter() - t0, final=k == len(todo))
    print(f"wrote {a.out}/injected.json, injected.md ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
