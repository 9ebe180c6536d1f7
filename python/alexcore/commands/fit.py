"""alexcore fit: maximum-likelihood fit of flight records (output error, or filter error)."""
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
    p.add_argument("--effects-from", metavar="DIAGNOSIS",
                   help="carry the effects a diagnosis named (its diagnosis.json, or the diagnose --out "
                        "directory) at their fitted values; turbulence is skipped (process noise)")
    p.add_argument("--method", choices=("output-error", "filter-error"), default="output-error",
                   help="output-error (default), or filter-error for turbulent records: an extended Kalman "
                        "filter on the flight's DAE with gust process noise, started from the output-error fit")
    p.add_argument("--holdout", nargs="+", default=[], help="records to validate the fitted model on")
    p.add_argument("--workers", type=worker_count, metavar="N",
                   help="threads for the Jacobian (default: one per core this process may use)")
    p.add_argument("--structure-check", action="store_true",
                   help="also free each parameter of data/fitting.toml [structure_check] one at a time, "
                        "rank them by likelihood ratio and keep the significant ones (stepwise): writes "
                        "structure.json and structure.png; fit.json is then the fit with them freed")
    p.add_argument("--candidates", help="with --structure-check: comma-separated parameters to free "
                                        "(default: data/fitting.toml [structure_check])")
    p.add_argument("--out", required=True, help="output directory: fit.json and fit.png")
    p.set_defaults(func=run)


def run(args):
    from ..atomic import atomic_outputs, prepare_output
    from ..fitting.flight_fit import fit_records
    from ..reports.fit import plot_fit
    out = prepare_output(args.out, directory=True)
    params = [s for s in args.params.split(",") if s]
    channels = args.channels.split(",") if args.channels is not None else None
    if args.candidates and not args.structure_check:
        raise ValueError("--candidates is an option of --structure-check")
    effects, start = list(args.effects), None
    if args.effects_from:
        from ..diagnosis.candidates import diagnosed_effects
        from ..progress import say
        diagnosed, start, skipped = diagnosed_effects(args.effects_from)
        effects += diagnosed
        say(f"fit: from {args.effects_from}: {', '.join(e.name for e in diagnosed) or 'no deterministic effect'}"
            + (f"; not carried: {', '.join(skipped)} (process noise: --method filter-error estimates its own)"
               if skipped else ""))
    if args.structure_check:
        if args.method != "output-error":
            raise ValueError("--structure-check runs output-error fits; it does not take --method filter-error")
        if args.holdout:
            raise ValueError("--structure-check fits the records alone; give the hold-out records "
                             "to a separate fit (without --holdout here)")
        return _structure(args, out, params, channels, effects, start)
    if args.method == "filter-error":
        from ..fitting.flight_filter_fit import fit_records_filter_error as fit_records
    fit = fit_records(args.records, params=params, channels=channels, effects=effects, holdout=args.holdout,
                      start=start, n_threads=args.workers)
    print(fit.result)
    if fit.holdout:
        print(f"hold-out cost {fit.holdout['cost']:.4f} per sample; " +
              ", ".join(f"{c} rms {s['rms']:.4g}" for c, s in fit.holdout["channels"].items()))
    with atomic_outputs(out / "fit.json", out / "fit.png") as (js, png):
        js.write_text(json.dumps(fit.to_json(), indent=1))
        plot_fit(fit, png)
    print(f"wrote {out / 'fit.json'} and {out / 'fit.png'}", file=sys.stderr)


def _structure(args, out, params, channels, effects, start):
    from ..atomic import atomic_outputs
    from ..reports.fit import plot_fit, plot_structure_check
    from ..config import settings
    from ..fitting.structure_check import check_structure
    candidates = [c for c in args.candidates.split(",") if c] if args.candidates else None
    check = check_structure(args.records, params=params, channels=channels, effects=effects, start=start,
                            candidates=candidates, n_threads=args.workers)
    print(check.base.result)
    print(check)
    if check.selected:
        print(f"with {', '.join(check.selected)} freed:")
        print(check.final.result)
    with atomic_outputs(out / "fit.json", out / "fit.png", out / "structure.json", out / "structure.png") as temps:
        temps[0].write_text(json.dumps(check.final.to_json(), indent=1))
        plot_fit(check.final, temps[1])
        temps[2].write_text(json.dumps(check.to_json(), indent=1))
        plot_structure_check(check, temps[3], settings("fitting")["structure_check"]["likelihood_ratio_threshold"])
    print(f"wrote fit.json, fit.png, structure.json and structure.png in {out}", file=sys.stderr)
