"""alexcore convert: between record formats (CSV+JSON pair, Parquet), and from plain CSV files."""
from dataclasses import replace
from pathlib import Path

from . import positive_number


def add_parser(sub):
    p = sub.add_parser("convert", help="convert a flight record, or import a plain CSV with a column mapping",
                       description="Read SRC (a record, or with --mapping/--column a plain CSV) and write it "
                                   "as --out: a stem or NAME.csv (NAME.csv + NAME.json) or NAME.parquet.")
    p.add_argument("src", help="record (stem, NAME.csv, NAME.json, NAME.parquet) or plain CSV file")
    p.add_argument("--out", required=True, help="stem, NAME.csv or NAME.parquet to write")
    p.add_argument("--mapping", help="mapping file (TOML or JSON) for a plain CSV; see docs/records.md")
    p.add_argument("--column", action="append", default=[], metavar="CHANNEL=COLUMN[:UNIT]",
                   help="map a plain CSV's column, e.g. psi=Heading:deg (repeatable; overrides --mapping)")
    p.add_argument("--rate", type=positive_number, help="row rate in Hz (default: from the mapping, or inferred)")
    p.add_argument("--meta", help="JSON file merged into the metadata (channel_rate_hz, noise_std, maneuvers ...), "
                                  "for a plain CSV or a record")
    p.add_argument("--delimiter", help="field delimiter of a plain CSV (default ',')")
    p.set_defaults(func=run)


def _column_arg(text):
    """CHANNEL=COLUMN[:UNIT]: a ':' always starts the unit (a column whose name holds ':' is mapped
    in a --mapping file)."""
    from ..keys import closest
    from ..records.record import RecordError, units
    name, eq, column = text.partition("=")
    if not eq or not name or not column:
        raise RecordError(f"--column {text!r}: expected CHANNEL=COLUMN[:UNIT]")
    head, colon, unit = column.rpartition(":")
    if not colon:
        return name, column
    if not head or unit not in units():
        near = closest(unit, units())
        raise RecordError(f"--column {text!r}: unknown unit {unit!r}" + (f" (did you mean '{near}'?)" if near else "")
                          + f"; known: {', '.join(units())} (a column name holding ':' goes in a --mapping file)")
    return name, {"column": head, "unit": unit}


def _meta_arg(path):
    from ..records.record import RecordError, read_json
    if path is None:
        return {}
    meta = read_json(path)
    if not isinstance(meta, dict):
        raise RecordError(f"{path}: the metadata must be a JSON object")
    return meta


def _mapped(args):
    from ..records.record import RecordError, load_mapping, read_csv_mapped
    spec = load_mapping(args.mapping) if args.mapping is not None else {"columns": {}}
    columns = dict(spec["columns"])
    columns.update(_column_arg(c) for c in args.column)
    if "t" not in columns:
        raise RecordError("convert: --mapping or --column must map the time channel 't' (e.g. --column t=Time)")
    meta = {**spec.get("meta", {}), **_meta_arg(args.meta)}
    return read_csv_mapped(args.src, columns, rate_hz=args.rate or spec.get("rate_hz"), meta=meta,
                           delimiter=spec.get("delimiter", ",") if args.delimiter is None else args.delimiter,
                           keep_unmapped=spec.get("keep_unmapped", True))


def run(args):
    from ..atomic import prepare_output
    from ..records.record import Record, RecordError, read_record, record_files, write_record
    for path in record_files(args.out):
        prepare_output(path)
    if args.mapping is not None or args.column:
        rec = _mapped(args)
    elif args.rate is not None or args.delimiter is not None:
        raise RecordError("convert: --rate and --delimiter are for a plain CSV (with --mapping or --column)")
    else:
        rec = read_record(args.src)
        if args.meta is not None:
            where = replace(rec.where, meta_file=f"{rec.where.meta_file} with {args.meta}")
            rec = Record(rec.data, {**rec.meta, **_meta_arg(args.meta)}, rec.source, where)
    inputs = {p.resolve() for p in (record_files(rec.source) if rec.source else [Path(args.src)])}
    clash = [str(p) for p in record_files(args.out) if p.resolve() in inputs]
    if clash:
        raise RecordError(f"convert: output {', '.join(clash)} would overwrite the input")
    for path in write_record(rec, args.out):
        print(path)
