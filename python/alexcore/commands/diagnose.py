"""alexcore diagnose: where the sim-to-real gap lies, which effects explain it, what remains."""
import sys

from ..parallel import worker_count


def add_parser(sub):
    p = sub.add_parser("diagnose", help="sim-to-real gap diagnosis: where, which effects, how far it shrinks")
    p.add_argument("--train", nargs="+", required=True, help="training records")
    p.add_argument("--holdout", nargs="+", required=True, help="hold-out records")
    p.add_argument("--effects", help="comma-separated candidate effects (default: all of the library)")
    p.add_argument("--channels", help="comma-separated channels to judge (default: those of data/diagnosis.toml "
                                      "that every record carries with a noise_std)")
    p.add_argument("--max-steps", type=worker_count, help="effects added at most (default: data/diagnosis.toml)")
    p.add_argument("--workers", type=worker_count, help="local refit processes (default: one per available core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the candidate refits on this Dask scheduler (default: local processes)")
    p.add_argument("--out", required=True, help="output directory: diagnosis.json, report.html")
    p.set_defaults(func=run)


def _names(text):
    return [e for e in text.split(",") if e] if text else None


def run(args):
    from ..atomic import prepare_output
    from ..diagnosis import diagnose
    from ..reports.diagnosis import write_diagnosis
    out = prepare_output(args.out, directory=True)
    result = diagnose(args.train, args.holdout, effects=_names(args.effects), channels=_names(args.channels),
                      scheduler=args.scheduler, max_workers=args.workers, max_steps=args.max_steps)
    write_diagnosis(result, out)
    v = result.report["verdict"]
    named = ", ".join(f"{e['effect']} ({100 * e['step_shrink']:.1f} %)" for e in v["effects"]) or "none"
    print(f"verdict: {named}; hold-out cost shrinks by {100 * v['shrink']:.1f} % in all"
          f"{'; a gap remains unexplained' if v['unexplained'] else ''}")
    for c in result.report["candidates"]:
        print(f"  {c['effect']:<24} shrink {c['shrink']:+.3f}  {'significant' if c['significant'] else ''}")
    print(f"wrote {out / 'diagnosis.json'} and {out / 'report.html'}", file=sys.stderr)
