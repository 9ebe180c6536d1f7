"""Fuzzing the input surfaces (issue 17) with Hypothesis, on a bounded and deterministic budget:
the record reader (CSV and JSON), the column-mapping import, the model TOML loader, the
effect-spec parser and the command-line arguments of every command.

The property: an input either loads, or raises the surface's ValueError subclass (RecordError,
ModelFileError, EffectError, CardError, OutputError) with a message naming the file, field or
option. Never another exception, no input taking more than LIMIT_S, and nothing non-finite passed
on silently. A command is never run to its long computation: the entry points of the work raise
WorkStarted instead. The inputs the campaign found are kept below as @example regression cases;
docs/robustness.md has the counts (pytest tests/test_fuzz.py --hypothesis-show-statistics)."""
import collections
import contextlib
import copy
import io
import json
import math
import re
import shutil
import signal
import tempfile
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import alexcore as ac
from alexcore.mechanics.effects import EffectError, parse_effects, registry
from alexcore.mechanics.model import DATA_DIR, ModelFileError
from alexcore.records.record import RecordError, channels, load_mapping, read_csv_mapped, units

from conftest import SHARED

# Deterministic (derandomize, no database: the same inputs on every run of this file) and bounded:
# the whole file runs in under a minute on the 2-core development machine.
FUZZ = settings(derandomize=True, database=None, deadline=None, max_examples=200,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
WORK = Path(tempfile.mkdtemp(prefix="alexcore-fuzz-"))


def base_record():
    """A valid 1 s record (50 rows, every channel) as (CSV lines split in fields, meta)."""
    assert SHARED.is_dir(), f"shared data not found at {SHARED} (set ALEXCORE_SHARED)"
    rec = ac.read_record(SHARED / "flight-data/dev/dev_nominal_train")
    meta = dict(rec.meta, maneuvers=[{"name": "trim", "t_start": 0.0, "t_end": 0.5}])
    ac.write_record(ac.Record(rec.data.iloc[:50], meta), WORK / "base")
    rows = [line.split(",") for line in (WORK / "base.csv").read_text().splitlines()]
    return rows, json.loads((WORK / "base.json").read_text())


ROWS, META = base_record()
NROWS, NCOLS = len(ROWS), len(ROWS[0])


def check_record(rec):
    """What a record that loaded must satisfy: finite times, no infinite sample."""
    assert np.all(np.isfinite(rec.t))
    for c in rec.channels:
        if c in channels():
            assert not np.any(np.isinf(rec.channel(c))), c


# What each surface made of the inputs tried (shrinking included), reported after the module.
OUTCOMES: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)


@pytest.fixture(scope="module", autouse=True)
def report_outcomes(request):
    yield
    shutil.rmtree(WORK, ignore_errors=True)
    with request.config.pluginmanager.get_plugin("capturemanager").global_and_fixture_disabled():
        for surface, counts in OUTCOMES.items():
            print(f"\nfuzz {surface}: {sum(counts.values())} inputs: "
                  + ", ".join(f"{n} {what}" for what, n in counts.most_common()), end="")


class Hang(BaseException):
    """An input took longer than LIMIT_S (not caught by the code under test, nor by main)."""


LIMIT_S = 10.0


@contextlib.contextmanager
def within_limit():
    """Fail an input that takes longer than LIMIT_S, rather than wait for it (Python code only:
    a call into the C++ core is interrupted when it returns)."""
    def hang(signum, frame):
        raise Hang(f"an input took more than {LIMIT_S:g} s")
    previous = signal.signal(signal.SIGALRM, hang)
    signal.setitimer(signal.ITIMER_REAL, LIMIT_S)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def loads_or_names(surface, load, error, *names):
    """load(), or ``error`` whose message holds one of ``names`` (the file, field or option)."""
    try:
        with warnings.catch_warnings(), within_limit():
            warnings.simplefilter("ignore")
            result = load()
    except error as e:
        OUTCOMES[surface][type(e).__name__] += 1
        assert any(n in str(e) for n in names), f"{type(e).__name__} names none of {names}: {e}"
        return None
    OUTCOMES[surface]["loaded"] += 1
    return result


# --------------------------------------------------------------------------- record CSV

CELL = st.one_of(
    st.sampled_from(["", "nan", "NaN", " nan ", "inf", "-inf", "1e309", "-0", "0x10", "1,5", "a", '"', '"a', "\x00",
                     " ", "1e-320", "True", "1_0", "١", "\ufeff0"]),
    st.floats().map(repr), st.integers().map(str), st.text(max_size=6))
CSV_EDIT = st.one_of(
    st.tuples(st.just("cell"), st.integers(0, NROWS - 1), st.integers(0, NCOLS - 1), CELL),
    st.tuples(st.just("drop"), st.integers(0, NROWS - 1)),
    st.tuples(st.just("duplicate"), st.integers(0, NROWS - 1)),
    st.tuples(st.just("insert"), st.integers(0, NROWS), st.text(max_size=20)),
    st.tuples(st.just("truncate"), st.integers(0, 4000)),
    st.tuples(st.just("bytes"), st.integers(0, 4000), st.binary(min_size=1, max_size=8)))


def apply_csv_edits(edits) -> bytes:
    rows = [list(r) for r in ROWS]
    cut, inserted = None, []
    for kind, *arg in edits:
        if kind == "cell" and arg[0] < len(rows) and arg[1] < len(rows[arg[0]]):
            rows[arg[0]][arg[1]] = arg[2]
        elif kind == "drop" and arg[0] < len(rows):
            del rows[arg[0]]
        elif kind == "duplicate" and arg[0] < len(rows):
            rows.insert(arg[0], list(rows[arg[0]]))
        elif kind == "insert":
            rows.insert(min(arg[0], len(rows)), [arg[1]])
        elif kind == "truncate":
            cut = arg[0]
        elif kind == "bytes":
            inserted.append(arg)
    data = "\n".join(",".join(r) for r in rows).encode("utf-8", "surrogatepass") + b"\n"
    for pos, blob in inserted:
        data = data[:pos] + blob + data[pos:]
    return data[:cut] if cut is not None else data


@FUZZ
@given(st.lists(CSV_EDIT, min_size=1, max_size=4))
@example([("bytes", 0, b"\xff\xfe")])                      # UTF-16 byte-order mark: was a raw UnicodeDecodeError
@example([("cell", 5, 3, "\udcff")])                      # a lone surrogate, written as invalid UTF-8
@example([("cell", 0, 0, "")])                            # a header cell without a name
@example([("cell", 3, 0, "nan")])                         # a missing time
@example([("truncate", 1500)])                            # a truncated line
@example([("cell", 0, 3, "t")])                           # a duplicate column name
def test_fuzz_record_csv(edits):
    csv_path, json_path = WORK / "r.csv", WORK / "r.json"
    csv_path.write_bytes(apply_csv_edits(edits))
    json_path.write_text(json.dumps(META))
    rec = loads_or_names("record CSV", lambda: ac.read_record(WORK / "r"), RecordError, str(csv_path), str(json_path))
    if rec is not None:
        check_record(rec)


# --------------------------------------------------------------------------- record JSON

JSON_VALUE = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3),
    max_leaves=6)


def meta_paths(value, prefix=()):
    out = [prefix] if prefix else []
    if isinstance(value, dict):
        for k, v in value.items():
            out += meta_paths(v, prefix + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += meta_paths(v, prefix + (i,))
    return out


PATHS = meta_paths(META)
JSON_EDIT = st.one_of(
    st.tuples(st.just("set"), st.sampled_from(PATHS), JSON_VALUE),
    st.tuples(st.just("delete"), st.sampled_from(PATHS)),
    st.tuples(st.just("add"), st.text(max_size=12), JSON_VALUE),
    st.tuples(st.just("truncate"), st.integers(0, 2000)))


def apply_json_edits(edits) -> str:
    meta = copy.deepcopy(META)
    cut = None
    for kind, *arg in edits:
        if kind == "truncate":
            cut = arg[0]
            continue
        if kind == "add":
            meta[arg[0]] = arg[1]
            continue
        *head, last = arg[0]
        node = meta
        try:
            for k in head:
                node = node[k]
            if kind == "set":
                node[last] = arg[1]
            else:
                del node[last]
        except (KeyError, IndexError, TypeError):
            pass   # an earlier edit removed or replaced the path
    text = json.dumps(meta)   # NaN and Infinity written as JSON constants, which the reader refuses
    return text[:cut] if cut is not None else text


@settings(FUZZ, max_examples=150)
@given(st.lists(JSON_EDIT, min_size=1, max_size=3))
@example([("set", ("rate_hz",), float("nan"))])           # a non-standard JSON constant
@example([("set", ("channel_rate_hz",), [])])             # a list where an object is wanted
@example([("set", ("camera", "width"), True)])            # a bool is not a pixel count
@example([("add", "noise_sdt", {})])                      # a misspelt key: warns, is kept
@example([("set", ("maneuvers", 0, "t_end"), 1e300)])     # a maneuver beyond the record
@example([("truncate", 10)])
def test_fuzz_record_json(edits):
    csv_path, json_path = WORK / "j.csv", WORK / "j.json"
    csv_path.write_text("\n".join(",".join(r) for r in ROWS) + "\n")
    json_path.write_text(apply_json_edits(edits))
    rec = loads_or_names("record JSON", lambda: ac.read_record(WORK / "j"), RecordError, str(json_path), str(csv_path))
    if rec is not None:
        check_record(rec)
        assert rec.rate_hz > 0 and math.isfinite(rec.rate_hz)


# --------------------------------------------------------------------------- record Parquet

def base_parquet() -> bytes:
    ac.write_record(ac.read_record(WORK / "base"), WORK / "base.parquet")
    return (WORK / "base.parquet").read_bytes()


PARQUET = base_parquet()


@settings(FUZZ, max_examples=100)
@given(st.integers(0, len(PARQUET)), st.binary(min_size=0, max_size=8), st.integers(0, 8),
       st.integers(0, len(PARQUET)))
@example(4, b"", 0, len(PARQUET) // 2)        # truncated
@example(0, b"PAR2", 4, len(PARQUET))         # a wrong magic number
def test_fuzz_record_parquet_bytes(pos, blob, overwrite, cut):
    """Bytes of a Parquet record inserted, overwritten or cut off: the schema metadata (the
    record's JSON), the column pages and the footer all get hit."""
    path = WORK / "p.parquet"
    path.write_bytes((PARQUET[:pos] + blob + PARQUET[pos + overwrite:])[:max(cut, 1)])
    rec = loads_or_names("record Parquet", lambda: ac.read_record(path), RecordError, str(path))
    if rec is not None:
        check_record(rec)


# --------------------------------------------------------------------------- column mapping

PLAIN = {"time": "t", "left": "delta_l", "right": "delta_r", "Heading": "psi", "roll": "p"}
COLUMNS = [*PLAIN, "nope", "", "t"]
MAP_SPEC = st.one_of(
    st.sampled_from(COLUMNS),
    st.fixed_dictionaries({"column": st.sampled_from(COLUMNS)},
                          optional={"unit": st.sampled_from([*units(), "fortnights", "", "DEG"])}),
    st.integers(), st.none(), JSON_VALUE)
VALID_MAPPING = {"t": "time", "delta_l": "left", "delta_r": "right"}
# A valid mapping with entries dropped, replaced or added, so that both outcomes are explored.
MAPPING = st.builds(lambda drop, extra: {**{k: v for k, v in VALID_MAPPING.items() if k not in drop}, **extra},
                    st.sets(st.sampled_from(list(VALID_MAPPING)), max_size=1),
                    st.dictionaries(st.sampled_from([*channels(), "bogus", "", "T"]), MAP_SPEC, max_size=2))


def plain_csv(delimiter: str) -> Path:
    header = ROWS[0]
    cols = {theirs: header.index(ours) for theirs, ours in PLAIN.items()}
    lines = [delimiter.join(cols)] + [delimiter.join(r[i] for i in cols.values()) for r in ROWS[1:]]
    path = WORK / "plain.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


@FUZZ
@given(MAPPING, st.none() | st.just(50.0) | st.floats(),
       st.just(",") | st.sampled_from([",", ";", "", "ab", "\n", '"', "\t"]), st.booleans())
@example({"t": "time", "delta_l": "left", "delta_r": "right"}, None, ",", True)   # a valid import
@example({"t": {"column": "time", "unit": "fortnights"}}, None, ",", True)        # an unknown unit
@example({"t": "time", "delta_l": "left", "delta_r": "right"}, None, "ab", True)  # was csv's TypeError
@example({"t": "time", "delta_l": "left", "delta_r": "right"}, float("nan"), ",", True)
def test_fuzz_column_mapping(mapping, rate, delimiter, keep):
    path = plain_csv(",")
    rec = loads_or_names("column mapping", lambda: read_csv_mapped(path, mapping, rate_hz=rate, delimiter=delimiter, keep_unmapped=keep),
                         RecordError, str(path), "<mapping>", "delimiter")
    if rec is not None:
        check_record(rec)


@settings(FUZZ, max_examples=100)
@given(st.dictionaries(st.sampled_from(["columns", "rate_hz", "delimiter", "keep_unmapped", "meta", "colums", "rate"]),
                       st.one_of(MAPPING, JSON_VALUE), max_size=4))
@example({"columns": {"t": "time"}, "rate_hz": "fast"})
@example({"columns": {"t": "time"}, "delimiter": 7})
@example({"columns": {"t": "time"}, "colums": {}})
def test_fuzz_mapping_file(spec):
    path = WORK / "map.json"
    path.write_text(json.dumps(spec))
    loads_or_names("mapping file", lambda: load_mapping(path), RecordError, str(path))


# --------------------------------------------------------------------------- model TOML

ALEX = tomllib.loads((DATA_DIR / "alex.toml").read_text())
MODEL_PATHS = meta_paths(ALEX)
TOML_VALUE = st.recursive(
    st.booleans() | st.integers() | st.floats() | st.text(max_size=6)
    | st.sampled_from(["canopy", "capsule", "world", "free", "revolute", "rig", "damp_lines", "canopy_cg"]),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(
        st.sampled_from(["p", "frame", "d", "lerp", "s", "cuboid", "rod", "x"]) | st.text(max_size=4), inner, max_size=3),
    max_leaves=8)
MODEL_EDIT = st.one_of(
    st.tuples(st.just("set"), st.sampled_from(MODEL_PATHS), TOML_VALUE),
    st.tuples(st.just("delete"), st.sampled_from(MODEL_PATHS)),
    st.tuples(st.just("add"), st.sampled_from(MODEL_PATHS), st.text(max_size=8), TOML_VALUE))


def apply_model_edits(edits) -> dict:
    raw = copy.deepcopy(ALEX)
    for kind, path, *arg in edits:
        node = raw
        try:
            for k in path[:-1]:
                node = node[k]
            if kind == "set":
                node[path[-1]] = arg[0]
            elif kind == "delete":
                del node[path[-1]]
            elif isinstance(node[path[-1]], dict):
                node[path[-1]][arg[0]] = arg[1]
        except (KeyError, IndexError, TypeError):
            pass
    return raw


@settings(FUZZ, max_examples=300)
@given(st.lists(MODEL_EDIT, min_size=1, max_size=3))
@example([("set", ("body", 0, "mass"), "heavy")])                       # issue 17: must name body and field
@example([("set", ("body", 1, "inertia"), {"rod": 1})])                 # was a TypeError (unpacking an int)
@example([("set", ("sites", "strap_l", "p"), {"lerp": [1], "s": 0.5})])
@example([("set", ("force", 0, "joints"), [["harness_l"]])])            # an unhashable joint name
@example([("set", ("constraint", 0, "site_a"), [])])                    # was an unhashable-type TypeError
@example([("set", ("parameters", "CL0"), float("nan"))])                # TOML has nan
@example([("set", ("force", 1, "dof"), 7)])                             # a dof the joint lacks (C++ check)
@example([("set", ("frames", "canopy", "rpy_deg"), [0, "x", 0])])
@example([("set", ("body", 0, "inertia"), [[1, 0, 0], [0, 1], [0, 0, 1]])])
def test_fuzz_model_file(edits):
    raw = apply_model_edits(edits)
    desc = loads_or_names("model file", lambda: ac.load_system(raw, source="fuzz.toml"), ModelFileError, "fuzz.toml:")
    if desc is not None:
        assert np.all(np.isfinite(desc.system.parameter_values))
        assert math.isfinite(desc.model.total_mass) and desc.model.total_mass > 0


@settings(FUZZ, max_examples=60)
@given(st.integers(0, 12000), st.binary(min_size=1, max_size=6))
@example(0, b"\xff\xfe")
def test_fuzz_model_file_bytes(pos, blob):
    text = (DATA_DIR / "alex.toml").read_bytes()
    path = WORK / "model.toml"
    path.write_bytes(text[:pos] + blob + text[pos:])
    loads_or_names("model file bytes", lambda: ac.load_system(path), ModelFileError, str(path))


# --------------------------------------------------------------------------- C++ text format

SYSTEM_TEXT = ac.serialize_system(ac.load_system(DATA_DIR / "alex.toml").system).splitlines()
SYSTEM_TOKEN = st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e308", "1e-320", "2147483648", "-2147483649",
                                "", "x", "world", "capsule", "canopy", "free", "revolute", "body", "end", "1 2"])
SYSTEM_EDIT = st.one_of(
    st.tuples(st.just("token"), st.integers(0, len(SYSTEM_TEXT) - 1), st.integers(0, 12), SYSTEM_TOKEN),
    st.tuples(st.just("drop"), st.integers(0, len(SYSTEM_TEXT) - 1)),
    st.tuples(st.just("repeat"), st.integers(0, len(SYSTEM_TEXT) - 1)),
    st.tuples(st.just("truncate"), st.integers(0, len(SYSTEM_TEXT))))


def apply_system_edits(edits) -> str:
    lines = list(SYSTEM_TEXT)
    for kind, i, *arg in edits:
        i = min(i, len(lines) - 1)
        if kind == "token" and lines:
            words = lines[i].split(" ")
            words[min(arg[0], len(words) - 1)] = arg[1]
            lines[i] = " ".join(words)
        elif kind == "drop" and lines:
            del lines[i]
        elif kind == "repeat" and lines:
            lines.insert(i, lines[i])
        elif kind == "truncate":
            lines = lines[:i]
    return "\n".join(lines) + "\n"


@settings(FUZZ, max_examples=300)
@given(st.lists(SYSTEM_EDIT, min_size=1, max_size=3))
@example([("token", 3, 1, "1000000000")])     # a body count far beyond the text
@example([("truncate", 100)])
@example([("token", 86, 4, "nan")])           # the first parameter's value: a nan was loaded
def test_fuzz_system_text(edits):
    """The C++ reader of the serialised system (the format the fit's workers receive): a loaded
    system has finite parameters and a positive mass; an error is a ModelError naming the text's
    line."""
    text = apply_system_edits(edits)
    system = loads_or_names("system text", lambda: ac.deserialize_system(text), ac.ModelError, "line ")
    if system is not None:
        assert np.all(np.isfinite(system.parameter_values))
        assert math.isfinite(system.model.total_mass) and system.model.total_mass > 0


# --------------------------------------------------------------------------- effect specs

EFFECT_TOKEN = st.sampled_from([*registry(), *{p for e in registry().values() for p in e["params"]},
                                ":", "=", ",", " ", "nan", "inf", "-inf", "1e400", "-1", "0", "0.3", "", "x", "=="])
EFFECT_TEXT = st.lists(EFFECT_TOKEN, max_size=8).map("".join) | st.text(max_size=20)


@settings(FUZZ, max_examples=300)
@given(st.one_of(EFFECT_TEXT, st.lists(EFFECT_TEXT, max_size=3),
                 st.lists(st.fixed_dictionaries({"name": st.sampled_from([*registry(), "x"]) | JSON_VALUE,
                                                 "params": st.dictionaries(EFFECT_TOKEN, JSON_VALUE, max_size=2)}),
                          max_size=2)))
@example("actuator_lag:tau_s=nan")
@example("imu_bias:=1")
@example([{"name": ["actuator_lag"], "params": {}}])    # an unhashable name
@example([{"name": "actuator_lag", "params": []}])      # params not a table
def test_fuzz_effect_specs(spec):
    effects = loads_or_names("effect specs", lambda: parse_effects(spec), EffectError, "effect")
    for e in effects or []:
        assert all(math.isfinite(v) for v in e.params.values())


# --------------------------------------------------------------------------- command-line arguments

class WorkStarted(BaseException):
    """Raised where a command's long computation would start (main does not catch it)."""


def _stop(*args, **kwargs):
    raise WorkStarted


WORK_ENTRY_POINTS = ["alexcore.mechanics.flight.Flight.build", "alexcore.reconstruction.flight_path.reconstruct",
                     "alexcore.reconstruction.video.track", "alexcore.diagnosis.diagnose",
                     "alexcore.reports.records.plot_record_figure", "alexcore.rnea",
                     "alexcore.mechanics.modes.suspended_equilibrium"]


def commands():
    """{command: (positionals, optionals, groups of which one is required)} from the parser itself,
    so that new options are fuzzed too."""
    from alexcore.cli import build_parser
    sub = next(a for a in build_parser()._actions if a.__class__.__name__ == "_SubParsersAction")
    out = {}
    for name, parser in sub.choices.items():
        acts = [a for a in parser._actions if a.dest != "help"]
        out[name] = ([a for a in acts if not a.option_strings],
                     [a for a in acts if a.option_strings and a.dest != "version"],
                     [g._group_actions for g in parser._mutually_exclusive_groups if g.required])
    return out


COMMANDS = commands()
ARG_VALUES = ["", "-1", "0", "1", "2.5", "nan", "inf", "1e9", "-5", "abc", "A", "trim", "lateral", "Cnda", "p,q",
              "imu_bias", "imu_bias:x=1", "t=t:fortnights", "t=t:ms", "psi=", "{rec}", "{rec}.csv", "{rec}.json",
              "{dir}", "{file}", "{dir}/new/out", "/proc/alexcore", "..", "-", "a\x00b", "{rec}.truth.json"]
VALUE = st.sampled_from(ARG_VALUES)


@st.composite
def argv(draw):
    name = draw(st.sampled_from(sorted(COMMANDS)))
    positionals, optionals, groups = COMMANDS[name]
    args = [name]
    for a in positionals:
        args += draw(st.lists(st.sampled_from(a.choices) if a.choices else VALUE, min_size=1,
                              max_size=2 if a.nargs == "+" else 1))
    # Required options and one of each required group mostly present, so that most inputs pass argparse.
    required = [a for a in optionals if a.required] + [draw(st.sampled_from(g)) for g in groups]
    chosen = [a for a in required if draw(st.integers(0, 9))] + draw(
        st.lists(st.sampled_from(optionals), max_size=3, unique_by=lambda a: a.dest))
    for a in {a.dest: a for a in chosen}.values():
        args.append(a.option_strings[-1])
        if a.nargs != 0:
            args.append(draw(st.sampled_from(a.choices) if a.choices and draw(st.booleans()) else VALUE))
    return args


@pytest.fixture(scope="module")
def cli_sandbox():
    """The work entry points stopped, and a scratch directory as the working directory."""
    import alexcore.diagnosis  # noqa: F401 (so that its attribute can be replaced)
    import alexcore.mechanics.modes  # noqa: F401
    import alexcore.reconstruction.flight_path  # noqa: F401
    import alexcore.reconstruction.video  # noqa: F401
    with pytest.MonkeyPatch.context() as mp:
        for target in WORK_ENTRY_POINTS:
            mp.setattr(target, _stop)
        scratch = WORK / "cwd"
        scratch.mkdir(exist_ok=True)
        mp.chdir(scratch)
        (scratch / "file").write_text("x")
        (scratch / "dir").mkdir(exist_ok=True)
        yield dict(rec=WORK / "base", dir=scratch / "dir", file=scratch / "file")


@settings(FUZZ, max_examples=300, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(argv())
@example(["simulate", "--card", "trim", "--duration", "1e9"])     # issue 17: was a numpy allocation traceback
@example(["simulate", "--inputs", "{rec}", "--duration", "-5"])   # issue 17: was an IndexError traceback
@example(["simulate", "--card", "trim", "--seed", "-1"])          # issue 17: did not name --seed
@example(["simulate", "--card", "trim", "--out", ""])             # issue 17: wrote a hidden ..csv
@example(["convert", "{rec}", "--column", "t=t:fortnights", "--out", "{dir}/o"])
@example(["convert", "{rec}", "--out", "a\x00b"])                 # a NUL in a path: was "embedded null byte"
@example(["info", "--model", "a\x00b"])
@example(["track", "v.mp4", "--record", "", "--out", "t.csv"])   # was ".: is a directory"
@example(["simulate", "--inputs", "", "--out", "x"])   # '' was taken for no --inputs: load_card(None), a TypeError
@example(["fit", "{rec}", "--holdout", "{rec}", "--out", "{dir}"])  # the same record twice
@example(["plot", "{rec}", "--out", "{file}/x.png"])
@example(["convert", "{rec}.truth.json", "--out", "x"])
@example(["modes", "--condition", "suspended", "--model", ""])    # was ": is a directory" (and '' read as the default)
def test_fuzz_command_line(cli_sandbox, args):
    from alexcore.cli import main
    args = [a.format(**cli_sandbox) for a in args]
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()), within_limit():
            rc = main(args)
    except WorkStarted:
        OUTCOMES["command line"]["reached the work"] += 1
        return
    except SystemExit as e:   # argparse: a usage error, naming the argument
        OUTCOMES["command line"]["usage error"] += 1
        assert e.code == 2 and "error: " in err.getvalue(), (args, err.getvalue())
        return
    message = err.getvalue()
    OUTCOMES["command line"][{0: "ran", 2: "refused"}.get(rc, f"exit {rc}")] += 1
    assert rc in (0, 2), (args, rc, message)
    if rc == 2:
        said = "".join(re.findall(r"^alexcore [\w-]+: error: (.*)$", message, re.M))
        named = [a for a in args[1:] if a and (a in said or repr(a) in said)] + [
            o for o in ("--", "record", "output", "effect", "model file", "card", "empty name") if o in said]
        assert said and named, f"{args}: the message names no argument: {message}"
        assert ".tmp" not in said, message
