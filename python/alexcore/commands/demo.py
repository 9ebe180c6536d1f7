"""alexcore demo: the main job on the built-in ALEX model: simulate a
training and a hold-out flight (cards A and B), trim and natural modes,
fit the paper's 13 lateral parameters from offset start values, validate on
the hold-out flight; then the sim-to-real gap: flights with an effect the
model lacks (data/demo.toml), diagnosed blind, and fitted without and with
what the diagnosis named; and write a report with its figures (reports.demo)."""
import json
import time

from . import number
from .. import progress


def add_parser(sub):
    p = sub.add_parser("demo", help="simulate, fit and report on the built-in ALEX model")
    p.add_argument("--out", default="alexcore-demo", help="output directory (default: alexcore-demo)")
    p.add_argument("--params", default="lateral", help="parameters or groups to fit (default: lateral)")
    p.add_argument("--offset", type=number, default=0.2, help="relative offset of the fit's start values (0.2)")
    p.add_argument("--no-gap", action="store_true", help="skip the sim-to-real gap diagnosis")
    p.set_defaults(func=run)


def run(args):
    import alexcore as ac
    from ..atomic import atomic_outputs, prepare_output
    from ..config import settings
    from ..fitting.flight_fit import fit_records
    from ..mechanics.flight import Flight
    from ..mechanics.modes import trim_modes
    from ..reports.demo import demo_report
    from ..reports.fit import plot_fit
    out = prepare_output(args.out, directory=True)
    say = lambda m: progress.say(f"[demo] {m}")
    t0 = time.perf_counter()
    flight = Flight.build()
    trim = flight.trim()
    say(f"trim: airspeed {trim.airspeed:.2f} m/s, sink {trim.sink_rate:.2f} m/s, L/D {trim.glide_ratio:.2f}")
    modes = trim_modes(flight)
    cfg = settings("demo")
    _fly(out, "", (), cfg["fit"]["seeds"])
    ac.plot_relative_motion([ac.read_record(out / "train")], out / "train_relative_motion.png")
    names = [n for p in args.params.split(",") for n in flight.description.groups.get(p, [p])]
    start = {n: v * (1.0 + args.offset) for n, v in flight.parameters.items() if n in names}
    say(f"fitting {len(names)} parameters from start values offset by {100 * args.offset:.0f} %")
    fit = fit_records([out / "train"], params=names, start=start, holdout=[out / "holdout"])
    gap = None if args.no_gap else _gap(out, cfg["gap"], names, start, say)
    with atomic_outputs(out / "fit.json", out / "fit.png", out / "modes.json", out / "report.md") as (fj, fp, mj, rp):
        fj.write_text(json.dumps(fit.to_json(), indent=1))
        plot_fit(fit, fp)
        mj.write_text(json.dumps(modes, indent=1))
        rp.write_text(demo_report(trim, modes, fit, names, args.offset, flight.parameters, gap,
                                  time.perf_counter() - t0))
    print((out / "report.md").read_text())
    say(f"wrote {out}/report.md, fit.json, fit.png, modes.json, train/holdout records"
        + ("" if gap is None else ", the gap's records and gap/diagnosis.json, report.html"))


def _fly(out, prefix: str, effects, seeds) -> None:
    """NAME train (card A) and holdout (card B) records with these effects."""
    import alexcore as ac
    for card, seed, name in (("A", seeds[0], "train"), ("B", seeds[1], "holdout")):
        rec, truth = ac.simulate_record(card, seed=seed, effects=effects, name=prefix + name)
        ac.write_simulation(rec, truth, out / (prefix + name))


def _gap(out, cfg: dict, names: list, start: dict, say) -> dict:
    """The sim-to-real gap: records flown with cfg's effects, diagnosed with every candidate (never
    told which), then the lateral fit on them without and with the effects the diagnosis named."""
    from ..diagnosis import diagnose
    from ..diagnosis.candidates import verdict_effects
    from ..fitting.flight_fit import fit_records
    from ..mechanics.effects import parse_effects
    from ..reports.diagnosis import write_diagnosis
    effects = parse_effects(cfg["effects"])
    say(f"gap: flying records with {', '.join(e.name for e in effects)}, which the model lacks; diagnosing blind")
    _fly(out, "gap_", effects, cfg["seeds"])
    result = diagnose([out / "gap_train"], [out / "gap_holdout"])
    (out / "gap").mkdir(exist_ok=True)
    write_diagnosis(result, out / "gap")
    named, values, _ = verdict_effects(result.report["verdict"], out / "gap" / "diagnosis.json")
    say(f"gap: diagnosis named {', '.join(e.name for e in named) or 'nothing'}")
    fits = {}
    for label, carried, extra in (("without", [], {}), ("with", named, values)):
        say(f"gap: fitting {len(names)} parameters {label} it" + (" (a model that lacks an effect converges "
                                                                  "slowly, if at all)" if label == "without" else ""))
        fits[label] = fit_records([out / "gap_train"], params=names, start={**start, **extra}, effects=carried)
    return {"true": effects, "report": result.report, "fits": fits}
