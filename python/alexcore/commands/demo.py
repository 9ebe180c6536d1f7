"""alexcore demo: the main job on the built-in ALEX model: simulate a
training and a hold-out flight (cards A and B), trim and natural modes,
fit the paper's 13 lateral parameters from offset start values, validate on
the hold-out flight, and write a report with its figures (reports.demo)."""
import json
import time

from . import number
from .. import progress


def add_parser(sub):
    p = sub.add_parser("demo", help="simulate, fit and report on the built-in ALEX model")
    p.add_argument("--out", default="alexcore-demo", help="output directory (default: alexcore-demo)")
    p.add_argument("--params", default="lateral", help="parameters or groups to fit (default: lateral)")
    p.add_argument("--offset", type=number, default=0.2, help="relative offset of the fit's start values (0.2)")
    p.set_defaults(func=run)


def run(args):
    import alexcore as ac
    from ..atomic import atomic_outputs, prepare_output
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
    for card, seed, name in (("A", 1, "train"), ("B", 2, "holdout")):
        rec, truth = ac.simulate_record(card, seed=seed, name=name)
        ac.write_simulation(rec, truth, out / name)
    ac.plot_relative_motion([ac.read_record(out / "train")], out / "train_relative_motion.png")
    names = [n for p in args.params.split(",") for n in flight.description.groups.get(p, [p])]
    start = {n: v * (1.0 + args.offset) for n, v in flight.parameters.items() if n in names}
    say(f"fitting {len(names)} parameters from start values offset by {100 * args.offset:.0f} %")
    fit = fit_records([out / "train"], params=names, start=start, holdout=[out / "holdout"])
    with atomic_outputs(out / "fit.json", out / "fit.png", out / "modes.json", out / "report.md") as (fj, fp, mj, rp):
        fj.write_text(json.dumps(fit.to_json(), indent=1))
        plot_fit(fit, fp)
        mj.write_text(json.dumps(modes, indent=1))
        rp.write_text(demo_report(trim, modes, fit, names, args.offset, flight.parameters, time.perf_counter() - t0))
    print((out / "report.md").read_text())
    say(f"wrote {out}/report.md, fit.json, fit.png, modes.json, train/holdout records")
