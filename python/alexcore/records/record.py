"""Flight records: NAME.csv + NAME.json (format alex-flight-record/1), Parquet, and plain CSV import.

A :class:`Record` holds the samples as a DataFrame (one row per sample, missing samples NaN, no
row ever dropped, extra columns kept) and the JSON metadata as a dict (every key kept). It is
validated when made; the rules and bounds live in data/records.toml and docs/records.md.
Readers never touch NAME.truth.json and never modify their inputs; writers write whole files or
nothing.
"""
from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .._core import number_fields
from ..atomic import atomic_outputs
from ..config import settings
from ..keys import check_keys, check_name, closest, read_toml


def channels() -> dict[str, dict]:
    """The channels a record may hold: dimension, bounds (data/records.toml, read on first use)."""
    return settings("records")["channels"]


def units() -> dict[str, dict]:
    """The units a mapped CSV may name: dimension, factor to SI (data/records.toml)."""
    return settings("records")["units"]


PARQUET_KEY = b"alex-flight-record"


class RecordError(ValueError):
    """A flight record that cannot be used; the message names the file and the line, column or field."""


class RecordWarning(UserWarning):
    """A record that loads but holds something that looks like a mistake (a misspelt metadata key)."""


@dataclass(frozen=True)
class Maneuver:
    """One segment of the flight-test card, in record time (s)."""
    name: str
    t_start: float
    t_end: float


@dataclass(frozen=True)
class Where:
    """How error messages name places: the file holding the samples, the one holding the metadata,
    and the file line of each row (None: name rows by their 0-based index)."""
    data_file: str
    meta_file: str
    lines: np.ndarray | None = None
    aliases: dict = field(default_factory=dict)   # channel -> how the source file names that column

    def row(self, i: int) -> str:
        return f"line {int(self.lines[i])}" if self.lines is not None else f"row {i}"

    def at(self, i: int, column: str) -> str:
        named = f"'{self.aliases[column]}' (as '{column}')" if column in self.aliases else f"'{column}'"
        return f"{self.data_file}: {self.row(i)}, column {named}"

    def field(self, name: str) -> str:
        return f"{self.meta_file}: field '{name}'"


def _where_for(source: Path | None, meta: dict) -> Where:
    if source is None:
        label = f"<record '{meta.get('flight', '?')}'>" if isinstance(meta, dict) else "<record>"
        return Where(label, label)
    if source.suffix == ".csv":
        return Where(str(source), str(source.with_suffix(".json")), None)
    return Where(str(source), f"{source} (metadata)")


@dataclass(frozen=True, eq=False)
class Record:
    """A flight record. ``data``: DataFrame indexed 0..N-1 with a ``t`` column (s) and one column
    per channel (SI units, radians; NaN = no sample). ``meta``: the JSON metadata, all keys kept.
    ``source``: the file it was read from (None if made in memory). ``where`` is set by the
    readers so that errors name file lines; leave it out when making a record yourself.
    Treat a record as immutable: derive new DataFrames rather than editing ``data`` in place."""
    data: pd.DataFrame
    meta: dict
    source: Path | None = None
    where: Where | None = field(default=None, repr=False)

    def __post_init__(self):
        if not isinstance(self.data, pd.DataFrame):
            raise TypeError("Record.data must be a pandas DataFrame")
        source = Path(self.source) if self.source is not None else None
        object.__setattr__(self, "source", source)
        object.__setattr__(self, "where", self.where or _where_for(source, self.meta))
        object.__setattr__(self, "data", _known_as_float(self.data.reset_index(drop=True), self.where))
        validate_record(self)

    def __repr__(self):
        return (f"Record('{self.meta.get('flight', '?')}', {len(self.data)} rows at {self.rate_hz:g} Hz, "
                f"channels {', '.join(self.channels)}, source={self.source})")

    @property
    def name(self) -> str:
        return str(self.meta.get("flight") or (self.source.stem if self.source else "record"))

    @property
    def t(self) -> np.ndarray:
        return self.channel("t")

    @property
    def rate_hz(self) -> float:
        return float(self.meta["rate_hz"])

    @property
    def channels(self) -> list[str]:
        return [c for c in self.data.columns if c != "t"]

    @property
    def channel_rates(self) -> dict[str, float]:
        """Every channel's sample rate (Hz); channels not listed in channel_rate_hz run at the row rate."""
        listed = self.meta.get("channel_rate_hz", {})
        return {c: float(listed.get(c, self.rate_hz)) for c in self.channels}

    @property
    def noise_std(self) -> dict[str, float]:
        return {c: float(s) for c, s in self.meta.get("noise_std", {}).items()}

    @property
    def camera(self) -> dict | None:
        return self.meta.get("camera")

    @property
    def markers(self) -> np.ndarray | None:
        """The four canopy markers (4 x 3, canopy axes, m) in the order of u1..u4, or None."""
        m = self.meta.get("markers_canopy_m")
        return None if m is None else np.array(m, dtype=float)

    @property
    def maneuvers(self) -> list[Maneuver]:
        return [Maneuver(str(m["name"]), float(m["t_start"]), float(m["t_end"]))
                for m in self.meta.get("maneuvers", [])]

    def channel(self, name: str) -> np.ndarray:
        """The channel's samples as a float array (a copy), NaN where there is no sample."""
        if name not in self.data.columns:
            raise RecordError(f"{self.where.data_file}: no channel '{name}' (have: {', '.join(self.data.columns)})")
        return self.data[name].to_numpy(dtype=float, copy=True)

    def valid(self, name: str) -> np.ndarray:
        """Boolean mask of the rows where the channel has a sample."""
        return ~np.isnan(self.channel(name))

    def segment(self, which: str | int) -> slice:
        """Rows of a maneuver, by name (must be unique) or index: t_start <= t < t_end, the last
        row included when the maneuver ends at the record's end."""
        man = self.maneuvers
        if isinstance(which, str):
            hits = [i for i, m in enumerate(man) if m.name == which]
            if len(hits) != 1:
                what = "no maneuver" if not hits else f"{len(hits)} maneuvers (indices {hits}); use an index"
                raise RecordError(f"{self.where.meta_file}: field 'maneuvers': {what} named '{which}' "
                                  f"(have: {', '.join(m.name for m in man)})")
            which = hits[0]
        if not -len(man) <= which < len(man):
            raise RecordError(f"{self.where.meta_file}: field 'maneuvers': no maneuver {which} (have {len(man)})")
        m, t = man[which], self.t
        half = 0.5 / self.rate_hz   # boundaries falling between samples belong to the later one
        i0 = int(np.searchsorted(t, m.t_start - half))
        i1 = len(t) if m.t_end >= t[-1] - half else int(np.searchsorted(t, m.t_end - half))
        return slice(i0, i1)


def require_channels(record: Record, names) -> None:
    """Raise RecordError naming the channels among ``names`` the record lacks (absent, or no sample at all)."""
    absent = [n for n in names if n not in record.data.columns]
    empty = [n for n in names if n not in absent and not np.any(record.valid(n))]
    what = ([f"lacks channel(s) {', '.join(map(repr, absent))}"] if absent else []) + \
        ([f"channel(s) {', '.join(map(repr, empty))} hold no sample at all (every row empty or nan)"] if empty else [])
    if what:
        raise RecordError(f"{record.where.data_file}: record '{record.name}' {'; '.join(what)} "
                          f"(has: {', '.join(record.channels)})")


def record_identity(record: Record) -> tuple[Path | None, str]:
    """(resolved path of its file or None, SHA-256 of its column names and samples): the samples'
    hash is the same for a copy under another name, in another format or with other line endings."""
    digest = hashlib.sha256("\0".join(map(str, record.data.columns)).encode())
    digest.update(pd.util.hash_pandas_object(record.data, index=False).to_numpy().tobytes())
    return (record.source.resolve() if record.source is not None else None), digest.hexdigest()


def check_distinct(train, holdout=()) -> None:
    """Refuse a record given twice, as two training records or as training and hold-out: twice in
    the training set it counts its samples twice (every Cramer-Rao std sqrt(2) too small), as its
    own hold-out it validates nothing. Records are the same if their files resolve to the same path
    or their samples are the same (record_identity: a copy under another name or format). Records
    are Record objects or anything read_record reads."""
    seen: dict = {}
    for role, recs in (("training", train), ("hold-out", holdout)):
        for rec in recs:
            rec = rec if isinstance(rec, Record) else read_record(rec)
            path, digest = record_identity(rec)
            label = f"{role} record {rec.where.data_file}"
            for key, how in ((path, "is the same file as"), (digest, "has the same samples as")):
                if key is not None and key in seen:
                    raise RecordError(f"{label} {how} {seen[key]}: each record may be given once "
                                      f"(a training record given twice makes every Cramer-Rao std "
                                      f"sqrt(2) too small; its own hold-out validates nothing)")
            seen.setdefault(path, label)
            seen.setdefault(digest, label)


# ---------------------------------------------------------------------------------------------
# validation

def _known_as_float(data: pd.DataFrame, where: Where) -> pd.DataFrame:
    dup = data.columns[data.columns.duplicated()].unique().tolist()
    if dup:
        raise RecordError(f"{where.data_file}: column(s) {', '.join(map(repr, dup))} appear more than once")
    for c in data.columns:
        if c in channels() and data[c].dtype != np.float64:
            try:
                data[c] = data[c].astype(np.float64)
            except (TypeError, ValueError):
                bad = next(i for i, v in enumerate(data[c]) if not _is_number(v))
                raise RecordError(f"{where.at(bad, c)}: not a number: {data[c].iloc[bad]!r}") from None
    return data


def _is_number(v) -> bool:
    try:
        float(v)
        return True
    except (TypeError, ValueError):
        return False


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def validate_record(record: Record) -> None:
    """Check a record against the format and the physical bounds; raise RecordError on the first problem."""
    w = record.where
    if not isinstance(record.meta, dict):
        raise RecordError(f"{w.meta_file}: the metadata must be a JSON object, not {type(record.meta).__name__}")
    rate = _validate_header(record.meta, w)
    _validate_columns(record.data, w)
    t = record.data["t"].to_numpy()
    _validate_time(t, rate, w)
    _validate_values(record.data, w)
    _validate_meta(record, rate, t, w)


def _validate_header(meta: dict, w: Where) -> float:
    fmt, known = meta.get("format"), settings("records")["format"]
    if fmt is None:
        raise RecordError(f"{w.field('format')}: missing (expected '{known}')")
    if fmt != known:
        family = known.split("/")[0] + "/"
        known_family = isinstance(fmt, str) and fmt.startswith(family)
        what = "unknown format version" if known_family else "not a flight record format"
        raise RecordError(f"{w.field('format')}: {what} {fmt!r} (this reader knows '{known}')")
    rate = meta.get("rate_hz")
    if not _number(rate) or rate <= 0:
        raise RecordError(f"{w.field('rate_hz')}: must be a positive number (the row rate in Hz), got {rate!r}")
    return float(rate)


def _validate_columns(data: pd.DataFrame, w: Where) -> None:
    missing = [c for c in settings("records")["required"] if c not in data.columns]
    if missing:
        header = "line 1" if w.lines is not None else "columns"
        raise RecordError(f"{w.data_file}: {header}: missing required column(s) {', '.join(map(repr, missing))} "
                          f"(have: {', '.join(map(str, data.columns))})")
    if len(data) == 0:
        raise RecordError(f"{w.data_file}: no samples")


def _first(mask: np.ndarray) -> int | None:
    idx = np.flatnonzero(mask)
    return int(idx[0]) if idx.size else None


def _validate_time(t: np.ndarray, rate: float, w: Where) -> None:
    if (i := _first(~np.isfinite(t))) is not None:
        what = "missing time" if np.isnan(t[i]) else f"non-finite time {float(t[i])!r}"
        raise RecordError(f"{w.at(i, 't')}: {what}")
    dt = np.diff(t)
    if (i := _first(dt <= 0)) is not None:
        raise RecordError(f"{w.at(i + 1, 't')}: time does not increase (t = {float(t[i + 1])!r} after {float(t[i])!r})")
    step = 1.0 / rate
    tol = settings("records")["time_step_tolerance"]
    if (i := _first(np.abs(dt / step - 1.0) > tol)) is not None:
        raise RecordError(f"{w.at(i + 1, 't')}: non-uniform time: step {float(dt[i])!r} s after t = {float(t[i])!r}, "
                          f"but rate_hz = {rate:g} gives {step:g} s (tolerance {tol:g} of a step)")
    drift = (t - t[0]) / step - np.arange(len(t))
    if (i := _first(np.abs(drift) > settings("records")["time_drift_tolerance"])) is not None:
        raise RecordError(f"{w.at(i, 't')}: time {float(t[i])!r} is {drift[i]:+.3g} steps away from t0 + i/rate_hz: "
                          f"the samples are not at rate_hz = {rate:g}")


def _validate_values(data: pd.DataFrame, w: Where) -> None:
    tol = settings("records")["bound_tolerance"]
    for c in data.columns:
        spec = channels().get(c)
        if spec is None or c == "t":
            continue   # extra columns are the user's business
        x = data[c].to_numpy()
        if (i := _first(np.isinf(x))) is not None:
            raise RecordError(f"{w.at(i, c)}: non-finite value {float(x[i])!r} (a missing sample is empty or nan)")
        lo, hi = spec.get("min", -np.inf) - tol, spec.get("max", np.inf) + tol
        with np.errstate(invalid="ignore"):
            out = (x < lo) | (x > hi)
        if (i := _first(out)) is not None:
            raise RecordError(f"{w.at(i, c)}: value {float(x[i])!r} outside the physical bounds "
                              f"[{spec.get('min', -np.inf):g}, {spec.get('max', np.inf):g}]")


def _validate_meta(record: Record, rate: float, t: np.ndarray, w: Where) -> None:
    meta, data = record.meta, record.data
    fmt, meta_keys = settings("records")["format"], settings("records")["meta_keys"]
    # Other keys are kept (tools add their own), but one close to a known key is likely a typo.
    for key in meta:
        near = None if key in meta_keys else closest(key, meta_keys)
        if near:
            warnings.warn(f"{w.field(key)}: not a key of {fmt}; did you mean '{near}'? (kept, but not read)",
                          RecordWarning, stacklevel=2)
    for key in ("flight", "vehicle", "notes"):
        if key in meta and not isinstance(meta[key], str):
            raise RecordError(f"{w.field(key)}: must be a string, got {meta[key]!r}")
    _validate_channel_rates(meta, data, rate, w)
    noise = _dict_field(meta, "noise_std", w)
    for c, s in noise.items():
        if not _number(s) or s < 0:
            raise RecordError(f"{w.field('noise_std.' + c)}: must be a number >= 0, got {s!r}")
    video = [c for c in settings("records")["video"]["pixel_channels"] if c in data.columns]
    if video and "camera" not in meta:
        raise RecordError(f"{w.field('camera')}: missing, but the record has marker pixel columns {', '.join(video)}")
    if "camera" in meta:
        _validate_camera(meta["camera"], w)
    if video and "markers_canopy_m" not in meta:
        raise RecordError(f"{w.field('markers_canopy_m')}: missing, but the record has marker pixel columns")
    if "markers_canopy_m" in meta:
        m = meta["markers_canopy_m"]
        if not (isinstance(m, list) and len(m) == 4
                and all(isinstance(r, list) and len(r) == 3 and all(map(_number, r)) for r in m)):
            raise RecordError(f"{w.field('markers_canopy_m')}: must be 4 rows of 3 numbers (m, canopy axes), got {m!r}")
    _validate_maneuvers(meta, rate, t, w)


def _dict_field(meta: dict, key: str, w: Where) -> dict:
    value = meta.get(key, {})
    if not isinstance(value, dict):
        raise RecordError(f"{w.field(key)}: must be a JSON object, got {value!r}")
    return value


def _validate_channel_rates(meta: dict, data: pd.DataFrame, rate: float, w: Where) -> None:
    for c, r in _dict_field(meta, "channel_rate_hz", w).items():
        f = w.field("channel_rate_hz." + c)
        if not _number(r) or r <= 0:
            raise RecordError(f"{f}: must be a positive number (Hz), got {r!r}")
        if r > rate * (1 + 1e-9):
            raise RecordError(f"{f}: {r:g} Hz is above the row rate rate_hz = {rate:g} Hz")
        k = round(rate / r)
        if abs(rate / r - k) > 1e-6 * k:
            raise RecordError(f"{f}: {r:g} Hz does not divide the row rate {rate:g} Hz (a sample every "
                              f"{rate / r:.4g} rows)")
        if k == 1 or c not in data.columns or data[c].dtype != np.float64:
            continue
        rows = np.flatnonzero(~np.isnan(data[c].to_numpy()))
        # A slower channel samples every k-th row; the first sample sets the phase.
        if rows.size and (i := _first(rows % k != rows[0] % k)) is not None:
            raise RecordError(f"{w.at(int(rows[i]), c)}: a sample on a row where channel_rate_hz.{c} = {r:g} Hz "
                              f"has none (every {k}th row, from {w.row(int(rows[0]))})")


def _validate_camera(cam, w: Where) -> None:
    if not isinstance(cam, dict):
        raise RecordError(f"{w.field('camera')}: must be a JSON object, got {cam!r}")
    video = settings("records")["video"]
    for key in video["camera_keys"]:
        if key not in cam:
            raise RecordError(f"{w.field('camera.' + key)}: missing")
    if cam["model"] not in video["camera_models"]:
        raise RecordError(f"{w.field('camera.model')}: unknown camera model {cam['model']!r} "
                          f"(known: {', '.join(video['camera_models'])})")
    for key in ("width", "height"):
        if not (isinstance(cam[key], int) and not isinstance(cam[key], bool) and cam[key] > 0):
            raise RecordError(f"{w.field('camera.' + key)}: must be a positive integer (px), got {cam[key]!r}")
    for key in ("fx", "fy", "cx", "cy", "k1", "k2"):
        if not _number(cam[key]) or (key in ("fx", "fy") and cam[key] <= 0):
            raise RecordError(f"{w.field('camera.' + key)}: must be a {'positive ' if key[0] == 'f' else ''}"
                              f"number, got {cam[key]!r}")
    for key in ("position_capsule_m", "rpy_capsule_rad"):
        v = cam[key]
        if not (isinstance(v, list) and len(v) == 3 and all(map(_number, v))):
            raise RecordError(f"{w.field('camera.' + key)}: must be 3 numbers, got {v!r}")


def _validate_maneuvers(meta: dict, rate: float, t: np.ndarray, w: Where) -> None:
    man = meta.get("maneuvers", [])
    if not isinstance(man, list):
        raise RecordError(f"{w.field('maneuvers')}: must be a list of {{name, t_start, t_end}}, got {man!r}")
    half = 0.5 / rate
    for k, m in enumerate(man):
        f = f"maneuvers[{k}]"
        if not isinstance(m, dict):
            raise RecordError(f"{w.field(f)}: must be an object {{name, t_start, t_end}}, got {m!r}")
        if not isinstance(m.get("name"), str):
            raise RecordError(f"{w.field(f + '.name')}: must be a string, got {m.get('name')!r}")
        for key in ("t_start", "t_end"):
            if not _number(m.get(key)):
                raise RecordError(f"{w.field(f'{f}.{key}')}: must be a number (s), got {m.get(key)!r}")
        if not m["t_start"] < m["t_end"]:
            raise RecordError(f"{w.field(f + '.t_end')}: {m['t_end']!r} is not after t_start = {m['t_start']!r}")
        for key in ("t_start", "t_end"):
            if not t[0] - half <= m[key] <= t[-1] + half:
                raise RecordError(f"{w.field(f'{f}.{key}')}: {m[key]!r} s lies outside the record "
                                  f"[{float(t[0])!r}, {float(t[-1])!r}] s")


# ---------------------------------------------------------------------------------------------
# reading

def _open_text(path: Path, what: str):
    """A text file users give, open for reading (UTF-8, a byte-order mark allowed); RecordError names it."""
    try:
        return open(path, newline="", encoding="utf-8-sig")
    except FileNotFoundError:
        raise RecordError(f"{path}: no such {what}") from None
    except IsADirectoryError:
        raise RecordError(f"{path}: is a directory, not a {what}") from None


def _read_text(path: Path, what: str) -> str:
    with _open_text(path, what) as f:
        try:
            return f.read()
        except UnicodeDecodeError as e:
            raise _not_utf8(path, e) from None


def _not_utf8(path: Path, e: UnicodeDecodeError) -> RecordError:
    return RecordError(f"{path}: not UTF-8 text (byte {e.start}: {e.reason}); records are UTF-8 "
                       f"(a file saved as UTF-16 or binary data cannot be read)")


def _reject_constant(name):
    raise ValueError(f"non-standard JSON constant {name}")


def read_json(path) -> dict:
    """A JSON file users give (a record's metadata), strict (no NaN constants); RecordError names the file."""
    path = Path(check_name(path, "JSON file", RecordError))
    text = _read_text(path, "file")
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as e:
        raise RecordError(f"{path}: line {e.lineno}, column {e.colno}: malformed JSON: {e.msg}") from None
    except ValueError as e:
        raise RecordError(f"{path}: malformed JSON: {e}") from None


def _parse_column(values: list[str], name: str, where: Where, numeric_only: bool):
    """Text fields -> float array ('' and nan are missing); a column that is not numeric is kept as
    text unless it must be numeric."""
    try:
        return np.array(values, dtype=np.float64)
    except ValueError:   # blank fields, or text
        pass
    try:
        return np.array([v if v.strip() else "nan" for v in values], dtype=np.float64)
    except ValueError:
        if not numeric_only:
            return np.array(values, dtype=object)
        bad = next(i for i, v in enumerate(values) if v.strip() and not _is_number(v))
        raise RecordError(f"{where.at(bad, name)}: not a number: {values[bad]!r}") from None


def _read_table(path: Path, delimiter: str = ","):
    """A delimited text file -> (header, list of text columns, file line of each row)."""
    with _open_text(path, "file") as f:
        return _parse_table(path, f, delimiter)


def _parse_table(path: Path, f, delimiter: str):
    reader = csv.reader(f, delimiter=delimiter)
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise RecordError(f"{path}: empty file (no header line)") from None
    except UnicodeDecodeError as e:
        raise _not_utf8(path, e) from None
    except csv.Error as e:
        raise RecordError(f"{path}: line 1: {e}") from None
    if "" in header:
        raise RecordError(f"{path}: line 1: column {header.index('') + 1} has no name")
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        raise RecordError(f"{path}: line 1: column(s) {', '.join(map(repr, dup))} appear more than once")
    rows, lines = [], []
    try:
        for row in reader:
            if not row:
                continue   # a blank line holds no sample
            if len(row) != len(header):
                raise RecordError(f"{path}: line {reader.line_num}: {len(row)} fields, but the header has "
                                  f"{len(header)} (truncated or malformed line)")
            rows.append(row)
            lines.append(reader.line_num)
    except UnicodeDecodeError as e:
        raise _not_utf8(path, e) from None
    except csv.Error as e:
        raise RecordError(f"{path}: line {reader.line_num}: {e}") from None
    columns = [list(c) for c in zip(*rows)] if rows else [[] for _ in header]
    return header, columns, np.array(lines, dtype=np.int64)


def record_files(stem_or_path) -> list[Path]:
    """The files of the record at this name: ``[NAME.parquet]``, or ``[NAME.csv, NAME.json]`` for a
    stem, NAME.csv or NAME.json (a stem keeps any dots in its name: ``F07.v2`` -> ``F07.v2.csv``)."""
    text = check_name(stem_or_path, "record", RecordError)
    p = Path(text)
    if text.endswith(os.sep) or p.name in ("", ".", ".."):
        raise RecordError(f"record {text!r}: no file name (give a stem dir/NAME, NAME.csv, NAME.json or NAME.parquet)")
    if p.name.endswith(".truth.json"):
        raise RecordError(f"{p}: is a synthetic record's truth, which readers never read; give the record "
                          f"{p.name[:-len('.truth.json')]} instead")
    if p.suffix == ".parquet":
        return [p]
    stem = p.with_suffix("") if p.suffix in (".csv", ".json") else p
    return [Path(f"{stem}.csv"), Path(f"{stem}.json")]


def read_record(stem_or_path) -> Record:
    """Read a record: a stem (``dir/NAME``), ``NAME.csv`` or ``NAME.json`` (the pair), or ``NAME.parquet``."""
    files = record_files(stem_or_path)
    if len(files) == 1:
        return _read_parquet(files[0])
    csv_path, json_path = files
    meta = read_json(json_path)
    header, columns, lines = _read_table(csv_path)
    where = Where(str(csv_path), str(json_path), lines)
    data = pd.DataFrame({h: _parse_column(col, h, where, h in channels()) for h, col in zip(header, columns)},
                        columns=header)
    return Record(data, meta, csv_path, where)


def _read_parquet(path: Path) -> Record:
    import pyarrow as pa
    import pyarrow.parquet as pq
    try:
        table = pq.read_table(path)
    except FileNotFoundError:
        raise RecordError(f"{path}: no such file") from None
    except (pa.ArrowException, OSError) as e:
        raise RecordError(f"{path}: not a readable Parquet file: {e}") from None
    md = table.schema.metadata or {}
    if PARQUET_KEY not in md:
        raise RecordError(f"{path}: no '{PARQUET_KEY.decode()}' schema metadata, so not a flight record "
                          f"(import plain tables with read_csv_mapped / alexcore convert --mapping)")
    try:
        meta = json.loads(md[PARQUET_KEY], parse_constant=_reject_constant)
    except ValueError as e:
        raise RecordError(f"{path}: metadata '{PARQUET_KEY.decode()}': malformed JSON: {e}") from None
    return Record(table.to_pandas(), meta, path)


# ---------------------------------------------------------------------------------------------
# writing

def _csv_field(text: str) -> str:
    """A text cell as the csv module's minimal quoting writes it."""
    return '"' + text.replace('"', '""') + '"' if any(c in text for c in ',"\r\n') else text


def _format_column(s: pd.Series) -> list[str]:
    if s.dtype.kind == "f":
        return number_fields(s.to_numpy(np.float64))   # the shortest text that reads back exactly
    return ["" if (x is None or (isinstance(x, float) and x != x)) else _csv_field(str(x)) for x in s.tolist()]


def record_csv_text(record: Record) -> str:
    # Joined by hand: csv.writer took 0.07 s of a 120 s record's 0.14 s.
    rows = map(",".join, zip(*(_format_column(record.data[c]) for c in record.data.columns)))
    header = ",".join(_csv_field(str(c)) for c in record.data.columns)
    return "\n".join([header, *(row or '""' for row in rows)]) + "\n"   # '""': a row of one empty cell is not blank


def record_json_text(record: Record) -> str:
    try:
        return json.dumps(record.meta, indent=1, allow_nan=False) + "\n"
    except (TypeError, ValueError) as e:
        raise RecordError(f"{record.where.meta_file}: metadata cannot be written as JSON: {e}") from None


def write_record(record: Record, dest) -> list[Path]:
    """Write ``dest.csv`` + ``dest.json`` (dest a stem, NAME.csv or NAME.json) or ``NAME.parquet``.
    The record is validated first; each file is written whole to a temporary file beside it and
    moved into place only when every file is complete. Returns the paths written."""
    validate_record(record)
    targets = record_files(dest)
    if len(targets) == 1:
        _write_parquet(record, targets[0])
        return targets
    texts = [record_csv_text(record), record_json_text(record)]
    with atomic_outputs(*targets) as temps:
        for tmp, text in zip(temps, texts):
            tmp.write_text(text, encoding="utf-8")
    return targets


def _write_parquet(record: Record, path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pa.Table.from_pandas(record.data, preserve_index=False)
    md = dict(table.schema.metadata or {})
    md[PARQUET_KEY] = record_json_text(record).encode()
    table = table.replace_schema_metadata(md)
    with atomic_outputs(path) as (tmp,):
        pq.write_table(table, tmp)


# ---------------------------------------------------------------------------------------------
# plain tables with a column mapping

def parse_mapping(mapping: dict, label: str = "<mapping>") -> dict[str, tuple[str, float]]:
    """``{channel: "Column" | {"column": "Column", "unit": "deg"}}`` -> ``{channel: (column, factor to SI)}``.
    A known channel's unit must have the channel's dimension."""
    out = {}
    if not isinstance(mapping, dict) or "t" not in mapping:
        raise RecordError(f"{label}: the column mapping must be a table that maps at least 't'")
    for name, spec in mapping.items():
        spec = {"column": spec} if isinstance(spec, str) else spec
        if not isinstance(spec, dict) or not isinstance(spec.get("column"), str):
            raise RecordError(f"{label}: field 'columns.{name}': must be a column name or "
                              f"{{column = \"...\", unit = \"...\"}}, got {spec!r}")
        unit = spec.get("unit")
        factor = 1.0
        if unit is not None:
            if unit not in units():
                raise RecordError(f"{label}: field 'columns.{name}.unit': unknown unit {unit!r} "
                                  f"(known: {', '.join(units())})")
            want = channels().get(name, {}).get("dimension")
            if want and units()[unit]["dimension"] != want:
                raise RecordError(f"{label}: field 'columns.{name}.unit': {unit!r} is a unit of "
                                  f"{units()[unit]['dimension']}, but '{name}' needs a unit of {want}")
            factor = float(units()[unit]["factor"])
        out[name] = (spec["column"], factor)
    return out


def load_mapping(path) -> dict:
    """A mapping file (TOML, or JSON by its suffix): ``[columns]`` (see parse_mapping), optional
    ``rate_hz``, ``delimiter``, ``keep_unmapped`` and ``[meta]``. Returns the parsed table."""
    path = Path(check_name(path, "mapping file", RecordError))
    if path.suffix == ".json":
        try:
            spec = json.loads(_read_text(path, "mapping file"), parse_constant=_reject_constant)
        except ValueError as e:
            raise RecordError(f"{path}: malformed mapping file: {e}") from None
    else:
        spec = read_toml(path, RecordError, "mapping file")
    if not isinstance(spec, dict):
        raise RecordError(f"{path}: a mapping file holds a table, got {spec!r}")
    check_keys(spec, ("columns", "rate_hz", "delimiter", "keep_unmapped", "meta"), f"{path}: top level", RecordError)
    parse_mapping(spec.get("columns"), str(path))
    rate = spec.get("rate_hz")
    if rate is not None and not (_number(rate) and rate > 0):
        raise RecordError(f"{path}: field 'rate_hz': must be a positive number (Hz), got {rate!r}")
    if not isinstance(spec.get("keep_unmapped", True), bool):
        raise RecordError(f"{path}: field 'keep_unmapped': must be true or false, got {spec['keep_unmapped']!r}")
    if not isinstance(spec.get("meta", {}), dict):
        raise RecordError(f"{path}: field 'meta': must be a table, got {spec['meta']!r}")
    _check_delimiter(spec.get("delimiter", ","), f"{path}: field 'delimiter'")
    return spec


def _check_delimiter(delimiter, where: str) -> None:
    if not (isinstance(delimiter, str) and len(delimiter) == 1 and delimiter not in "\r\n\""):
        raise RecordError(f"{where}: the delimiter must be one character (not a quote or line break), "
                          f"got {delimiter!r}")


def read_csv_mapped(path, mapping: dict, rate_hz: float | None = None, meta: dict | None = None,
                    delimiter: str = ",", keep_unmapped: bool = True) -> Record:
    """Read a plain delimited file whose columns have other names and units.

    ``mapping``: ``{channel: "Column" | {"column": ..., "unit": ...}}`` (units in data/records.toml).
    Time is shifted to start at 0 (the source's start is kept in meta ``time_offset_s``).
    ``rate_hz``: the row rate; by default inferred from the median time step. ``meta``: merged
    into the record's metadata (e.g. channel_rate_hz, noise_std, maneuvers in record time).
    Unmapped columns are kept under their own names unless ``keep_unmapped`` is false."""
    path = Path(check_name(path, "CSV file", RecordError))
    cols = parse_mapping(mapping, "<mapping>")
    _check_delimiter(delimiter, "delimiter")
    header, columns, lines = _read_table(path, delimiter)
    where = Where(str(path), f"{path} (metadata)", lines, {n: c for n, (c, _) in cols.items() if c != n})
    by_name = dict(zip(header, columns))
    data = {}
    for name, (column, factor) in cols.items():
        if column not in by_name:
            raise RecordError(f"{path}: line 1: no column '{column}' (mapped to '{name}'; have: {', '.join(header)})")
        data[name] = factor * _parse_column(by_name[column], name, where, True)
    if keep_unmapped:
        used = {c for c, _ in cols.values()}
        for h in header:
            if h not in used and h not in data:
                data[h] = _parse_column(by_name[h], h, where, False)
    t = data["t"]
    if t.size and np.isfinite(t[0]):
        offset = float(t[0])
        data["t"] = t - offset
    else:
        offset = 0.0   # validation reports the bad time
    full = {"format": settings("records")["format"], "flight": path.stem}
    full.update(meta or {})
    if rate_hz is None:
        rate_hz = full.get("rate_hz") or _infer_rate(data["t"], where)
    full["rate_hz"] = float(rate_hz) if _number(rate_hz) else rate_hz   # else validation names it
    full["time_offset_s"] = offset
    return Record(pd.DataFrame(data), full, None, where)


def _infer_rate(t: np.ndarray, where: Where) -> float:
    dt = np.diff(t)
    dt = dt[np.isfinite(dt) & (dt > 0)]
    if dt.size == 0:
        raise RecordError(f"{where.data_file}: cannot infer the row rate from fewer than two increasing times; "
                          f"give rate_hz")
    rate = 1.0 / float(np.median(dt))
    return float(round(rate)) if abs(rate - round(rate)) < 1e-6 * rate else rate
