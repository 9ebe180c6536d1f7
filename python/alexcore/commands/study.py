"""alexcore study: the paper's section-10 studies on the standard actuator input (branch
switches, parameter doubling, rigid vs flexible); PNG plots and tables (CSV, markdown)."""
from ..parallel import worker_count


def add_parser(sub):
    p = sub.add_parser("study", help="branch switches, parameter doubling, rigid vs flexible (paper section 10)")
    p.add_argument("which", choices=["switches", "doubling", "rigid", "all"], help="the study to run")
    p.add_argument("--out", required=True, metavar="DIR", help="directory for <study>.png, .csv and .md")
    p.add_argument("--workers", type=worker_count, metavar="N",
                   help="parallel simulation processes (default: one per core this process may use)")
    p.set_defaults(func=run)


def run(args):
    from ..atomic import prepare_output
    from ..progress import say
    prepare_output(args.out, directory=True)
    from ..mechanics.studies import markdown, run_study
    tables = run_study(args.which, args.out, workers=args.workers, progress=say)
    for name, table in tables.items():
        print(f"## {name}\n")
        print(markdown(table))
