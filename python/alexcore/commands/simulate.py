"""alexcore simulate: a synthetic flight record (NAME.csv, NAME.json, NAME.truth.json) from a
maneuver card, or from the strokes of an existing record."""
import argparse
import math

from . import number


def _checked(check, convert):
    """An argparse type: convert the text, then the library's check (records.synthetic), so that a bad
    value is refused before any work, by argparse naming the option."""
    def parse(text):
        from ..records import synthetic
        value = convert(text)   # a ValueError here: argparse says "invalid <type> value"
        try:
            return getattr(synthetic, check)(value)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    parse.__name__ = convert.__name__   # argparse names the type in "invalid <name> value"
    return parse


def add_parser(sub):
    p = sub.add_parser("simulate", help="fly a maneuver card (or a record's strokes) and write a synthetic record")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--card", help="built-in card (A, B, trim, turns, doublet, symmetric, standard) or a card file")
    src.add_argument("--inputs", metavar="RECORD", help="fly the commanded strokes of this record (stem, NAME.csv, "
                                                        "NAME.json or NAME.parquet), from trim at its initial heading")
    p.add_argument("--duration", type=_checked("check_duration", float),
                   help="seconds to fly (default: the card's or the record's length)")
    p.add_argument("--effects", action="append", default=[], metavar="ID[:param=value,...]",
                   help="switch an effect on (repeatable), e.g. actuator_lag:tau_s=0.3,delay_s=0.1 or imu_bias "
                        "(defaults); see docs/effects.md")
    p.add_argument("--seed", type=_checked("check_seed", int), default=0,
                   help="random seed of turbulence and sensor noise (default 0)")
    p.add_argument("--heading", type=number, metavar="DEG", help="initial heading [deg] (default: 0 for a card, "
                                                                 "the record's for --inputs)")
    p.add_argument("--out", required=True, metavar="NAME", help="output stem: writes NAME.csv, NAME.json, NAME.truth.json")
    p.set_defaults(func=run)


def run(args):
    from pathlib import Path

    from ..atomic import prepare_output
    from ..records.synthetic import simulate_record, simulation_files, write_simulation
    from ..records.record import read_record
    for path in simulation_files(args.out):
        prepare_output(path)
    source = read_record(args.inputs) if args.inputs is not None else args.card
    heading = None if args.heading is None else math.radians(args.heading)
    out = Path(args.out)
    name = out.stem if out.suffix in (".csv", ".json") else out.name
    record, truth = simulate_record(source, duration=args.duration, effects=args.effects, seed=args.seed,
                                    name=name, heading=heading)
    for path in write_simulation(record, truth, args.out):
        print(f"wrote {path}")
