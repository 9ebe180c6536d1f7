"""alexcore diagnose: where the sim-to-real gap lies and which effect explains it."""
import json
import sys
from pathlib import Path


def add_parser(sub):
    p = sub.add_parser("diagnose", help="sim-to-real gap diagnosis: where, which effect, how far it shrinks")
    p.add_argument("--train", nargs="+", required=True, help="training records")
    p.add_argument("--holdout", nargs="+", required=True, help="hold-out records")
    p.add_argument("--effects", help="comma-separated candidate effects (default: all of the library)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the candidate refits on this Dask scheduler (default: local processes, one per core)")
    p.add_argument("--out", required=True, help="output directory: diagnosis.json, report.html")
    p.set_defaults(func=run)


def run(args):
    from ..atomic import atomic_outputs
    from ..diagnosis import CONFIG, diagnose
    from ..diagnosis_report import write_html
    effects = [e for e in args.effects.split(",") if e] if args.effects else None
    report = diagnose(args.train, args.holdout, effects=effects, scheduler=args.scheduler)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_outputs(out / "diagnosis.json", out / "report.html") as (js, page):
        write_html(report, page, list(CONFIG["channels"]))
        js.write_text(json.dumps({k: v for k, v in report.items() if not k.startswith("_")}, indent=1))
    v = report["verdict"]
    print(f"verdict: {v['effect']} (hold-out cost shrinks by {100 * v['shrink']:.1f} %)")
    for c in report["candidates"]:
        print(f"  {c['effect']:<24} shrink {c['shrink']:+.3f}  {'significant' if c['significant'] else ''}")
    print(f"wrote {out / 'diagnosis.json'} and {out / 'report.html'}", file=sys.stderr)
