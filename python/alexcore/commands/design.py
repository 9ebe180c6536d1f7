"""alexcore design: a maneuver card that maximises the information of chosen parameters."""
import sys

from . import positive_number


def add_parser(sub):
    p = sub.add_parser("design", help="propose a D-optimal maneuver card for the chosen parameters")
    p.add_argument("--params", default="lateral",
                   help="comma-separated parameter names or groups (lateral, longitudinal); default lateral")
    p.add_argument("--duration", type=positive_number, default=120.0, help="card length [s] (default 120)")
    p.add_argument("--channels", help="comma-separated channels of the fit (default: data/fitting.toml)")
    p.add_argument("--name", default="designed", help="the card's name (default 'designed')")
    p.add_argument("--out", required=True, metavar="CARD",
                   help="the card file to write (TOML, docs/cards.md); CARD.png beside it shows it")
    p.set_defaults(func=run)


def run(args):
    from ..atomic import atomic_outputs, prepare_output
    from ..config import settings
    from ..fitting.design import card_toml, design_card, reference_information
    from ..reports.fit import plot_design
    out = prepare_output(args.out)
    png = prepare_output(out.with_suffix(".png"))
    params = [s for s in args.params.split(",") if s]
    params = params[0] if len(params) == 1 else params
    channels = args.channels.split(",") if args.channels else None
    card, blocks, info = design_card(params, args.duration, channels, name=args.name)
    reference = reference_information(card.duration_s, params, channels)
    ours, theirs = info.relative_std(), reference.relative_std()
    ref = settings("design")["design"]["reference_card"]
    print(f"{'parameter':<14}{'card ' + ref:>12}{args.name:>12}{'ratio':>8}   "
          "(predicted Cramer-Rao std / |nominal value|)")
    for n in info.names:
        print(f"{n:<14}{theirs[n]:>12.4g}{ours[n]:>12.4g}{ours[n] / theirs[n]:>8.2f}")
    worst_ref, worst = max(theirs.values()), max(ours.values())
    print(f"largest relative std: card {ref} {worst_ref:.4g}, {args.name} {worst:.4g} "
          f"(ratio {worst / worst_ref:.2f})")
    header = (f"Designed by `alexcore design --params {args.params} --duration {args.duration:g}`: greedy D-optimal\n"
              f"over the blocks of data/design.toml. Predicted largest relative Cramer-Rao std {worst:.4g}\n"
              f"(card {ref}: {worst_ref:.4g}).")
    with atomic_outputs(out, png) as (card_tmp, png_tmp):
        card_tmp.write_text(card_toml(card, header), encoding="utf-8")
        plot_design(card, info, reference, ref, png_tmp)
    print(f"wrote {out} and {png}", file=sys.stderr)
