"""alexcore fit: maximum-likelihood fit of flight records (output error)."""
import json
import sys

from ..parallel import worker_count


def add_parser(sub):
    p = sub.add_parser("fit", help="fit model parameters to flight records (output error, Cramer-Rao bounds)")
    p.add_argument("records", nargs="+", help="record stems or files to fit (shared parameters)")
    p.add_argument("--params", default="lateral",
                   help="comma-separated parameter names or groups (lateral, longitudinal); default lateral")
    p.add_argument("--channels", help="comma-separated channels to fit (default: data/fitting.toml)")
    p.add_argument("--effects", action="append", default=[], metavar="ID:param=value,...",
                   help="switch an effect on in the model (repeatable); its parameters are named effect.param")
    p.add_argument("--holdout", nargs="+", default=[], help="records to validate the fitted model on")
    p.add_argument("--workers", type=worker_count, metavar="N",
                   help="threads for the Jacobian (default: one per core this process may use)")
    p.add_argument("--out", required=True, help="output directory: fit.json and fit.png")
    p.set_defaults(func=run)


def run(args):
    from ..atomic import atomic_outputs, prepare_output
    from ..fitting import fit_records
    from ..plots_fit import plot_fit
    out = prepare_output(args.out, directory=True)
    params = [s for s in args.params.split(",") if s]
    channels = args.channels.split(",") if args.channels is not None else None
    fit = fit_records(args.records, params=params, channels=channels, effects=args.effects, holdout=args.holdout,
                      n_threads=args.workers)
    print(fit.result)
    if fit.holdout:
        print(f"hold-out cost {fit.holdout['cost']:.4f} per sample; " +
              ", ".join(f"{c} rms {s['rms']:.4g}" for c, s in fit.holdout["channels"].items()))
    with atomic_outputs(out / "fit.json", out / "fit.png") as (js, png):
        js.write_text(json.dumps(fit.to_json(), indent=1))
        plot_fit(fit, png)
    print(f"wrote {out / 'fit.json'} and {out / 'fit.png'}", file=sys.stderr)
