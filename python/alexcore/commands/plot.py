"""alexcore plot: figures of flight records (Fig. 7 relative motion, inputs, sensors)."""


def add_parser(sub):
    from ..config import settings
    p = sub.add_parser("plot", help="plot flight records (several overlay, e.g. measured and simulated)")
    p.add_argument("records", nargs="+", metavar="NAME",
                   help="record: stem dir/NAME, NAME.csv, NAME.json or NAME.parquet")
    p.add_argument("--fig", choices=sorted(settings("plots")), default="relative-motion",
                   help="figure to draw (default: relative-motion, the paper's Fig. 7)")
    p.add_argument("--out", help="PNG file to write (default: FIRSTNAME_FIG.png in the current directory)")
    p.set_defaults(func=run)


def run(args):
    from ..atomic import prepare_output
    from ..reports.records import plot_record_figure
    from ..records.record import read_record
    records = [read_record(r) for r in args.records]
    out = prepare_output(args.out if args.out is not None else f"{records[0].name}_{args.fig}.png")
    print(plot_record_figure(records, args.fig, out))
