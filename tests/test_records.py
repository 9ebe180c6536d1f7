"""Flight records: reading the dev records, exact round trips (CSV+JSON, Parquet), plain CSV import
with units, validation messages, untouched inputs, atomic writes, and the record figures."""
import builtins
import hashlib
import io
import json
import re
import math
import os

import numpy as np
import pandas as pd
import pytest

import alexcore as ac
from alexcore.cli import main as cli

DEV = "flight-data/dev"


def dev_records(shared):
    return sorted(p.with_suffix("") for p in (shared / DEV).glob("*.json") if not p.name.endswith(".truth.json"))


@pytest.fixture
def nominal(shared):
    return ac.read_record(shared / DEV / "dev_nominal_train")


def digest(paths):
    return {str(p): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns) for p in paths}


def same_data(a: pd.DataFrame, b: pd.DataFrame):
    """Bitwise equal columns (NaN positions included), same names and order."""
    assert list(a.columns) == list(b.columns)
    for c in a.columns:
        x, y = a[c].to_numpy(), b[c].to_numpy()
        if x.dtype.kind == "f":
            assert y.dtype.kind == "f", c
            assert np.array_equal(x.view(np.int64), y.view(np.int64)), c
        else:
            assert list(x) == list(y), c


# --------------------------------------------------------------------------- reading

def test_every_dev_record_reads_whole(shared):
    stems = dev_records(shared)
    pairs = re.findall(r"`dev_(\w+)_train`", (shared / DEV / "README.md").read_text())
    assert len(stems) == 2 * len(pairs) >= 10   # every pair of the dev README, train and hold-out
    for stem in stems:
        rec = ac.read_record(stem)
        assert len(rec.data) == 6001 and list(rec.data.index) == list(range(6001))
        # Cross-check against pandas' own reader of the same CSV: same values, same missing samples.
        peer = pd.read_csv(f"{stem}.csv")
        same_data(rec.data, peer)
        assert rec.rate_hz == 50.0 and rec.t[0] == 0.0 and rec.t[-1] == pytest.approx(120.0)
        for c in ("xm", "ym", "psi_rel", "u1", "v4"):
            assert rec.channel_rates[c] == 25.0
            assert np.isnan(rec.channel(c)[1::2]).all()           # 25 Hz: odd rows empty
            even = rec.valid(c)[0::2]
            assert 0.9 * even.size < even.sum() < even.size       # with a few dropouts
        assert rec.channel_rates["p"] == 50.0 and rec.valid("p").all()
        assert rec.noise_std["xm"] == 0.02 and rec.markers.shape == (4, 3) and rec.camera["fx"] == 420.0
        man = rec.maneuvers
        assert len(man) >= 5 and all(isinstance(m, ac.Maneuver) and m.t_start < m.t_end for m in man)
        assert man[0].t_start == 0.0 and man[-1].t_end == 120.0
        card = json.loads(stem.with_suffix(".json").read_text())["maneuvers"]
        assert [m.name for m in man] == [m["name"] for m in card]


def test_stem_csv_json_name_the_same_record(shared, nominal):
    stem = shared / DEV / "dev_nominal_train"
    for name in (f"{stem}.csv", f"{stem}.json", str(stem)):
        same_data(ac.read_record(name).data, nominal.data)
    with pytest.raises(ac.RecordError, match="truth"):
        ac.read_record(f"{stem}.truth.json")


def test_readers_never_open_truth_and_never_change_inputs(shared, monkeypatch, tmp_path):
    stems = dev_records(shared)
    files = [p for p in (shared / DEV).iterdir()]
    before = digest(files)
    opened = []
    real_open = builtins.open

    def spy(file, *a, **kw):
        opened.append(str(file))
        return real_open(file, *a, **kw)
    monkeypatch.setattr(builtins, "open", spy)
    monkeypatch.setattr(io, "open", spy)
    for stem in stems:
        ac.read_record(stem)
    monkeypatch.undo()
    assert opened and not [f for f in opened if f.endswith(".truth.json")]
    # Parquet and the mapped import leave their inputs alone too.
    rec = ac.read_record(stems[0])
    ac.write_record(rec, tmp_path / "r.parquet")
    plain = tmp_path / "plain.csv"
    rec.data.to_csv(plain, index=False)
    own = [tmp_path / "r.parquet", plain]
    mine = digest(own)
    ac.read_record(tmp_path / "r.parquet")
    ac.read_csv_mapped(plain, {"t": "t", "delta_l": "delta_l", "delta_r": "delta_r"}, rate_hz=50, keep_unmapped=False)
    assert digest(files) == before and digest(own) == mine


def test_segments_tile_the_card(nominal):
    segs = [nominal.segment(i) for i in range(len(nominal.maneuvers))]
    assert segs[0].start == 0 and segs[-1].stop == len(nominal.data)
    assert all(a.stop == b.start for a, b in zip(segs, segs[1:]))
    t = nominal.t
    for m, s in zip(nominal.maneuvers, segs):
        assert t[s][0] == pytest.approx(m.t_start) and t[s][-1] <= m.t_end
    assert nominal.segment("left turn") == segs[1]
    with pytest.raises(ac.RecordError, match="2 maneuvers .*'trim'"):
        nominal.segment("trim")   # card A starts and ends with trim
    with pytest.raises(ac.RecordError, match="no maneuver named 'loop'"):
        nominal.segment("loop")


def test_require_channels(nominal):
    ac.require_channels(nominal, ["p", "xm"])
    lacking = ac.Record(nominal.data.drop(columns=["xm"]).assign(ym=np.nan), nominal.meta)
    with pytest.raises(ac.RecordError, match="lacks channel\\(s\\) 'xm'; channel\\(s\\) 'ym' hold no sample at all"):
        ac.require_channels(lacking, ["p", "xm", "ym"])
    with pytest.raises(ac.RecordError, match="no channel 'nope'"):
        nominal.channel("nope")


# --------------------------------------------------------------------------- writing

def test_round_trip_is_exact(nominal, tmp_path):
    data = nominal.data.copy()
    data.loc[3, "p"] = 0.1 + 0.2            # needs all 17 digits
    data.loc[4, "q"] = -0.0
    data.loc[5, "r"] = 5e-324
    data.loc[6, "ax"] = np.nan              # a missing sample at the row rate
    data["comment"] = ["a, quoted \"text\"\non two lines"] + [""] * (len(data) - 1)   # extra columns are kept
    data["extra_num"] = np.linspace(0, 1, len(data))
    data.loc[7:9, "extra_num"] = 1e300, -100.0, 1e16
    rec = ac.Record(data, dict(nominal.meta, custom_key={"kept": [1, 2]}))
    paths = ac.write_record(rec, tmp_path / "out")
    assert [p.name for p in paths] == ["out.csv", "out.json"]
    back = ac.read_record(tmp_path / "out")
    same_data(back.data, rec.data)
    assert back.meta == rec.meta and math.copysign(1, back.data.loc[4, "q"]) == -1
    first = [p.read_bytes() for p in paths]
    ac.write_record(back, tmp_path / "out.csv")      # writing what was read changes nothing
    assert [p.read_bytes() for p in paths] == first
    assert sorted(os.listdir(tmp_path)) == ["out.csv", "out.json"]


def test_parquet_round_trip(nominal, tmp_path):
    rec = ac.Record(nominal.data.assign(label=["x"] * len(nominal.data)), nominal.meta)
    ac.write_record(rec, tmp_path / "r.parquet")
    back = ac.read_record(tmp_path / "r.parquet")
    same_data(back.data, rec.data)
    assert back.meta == rec.meta and back.channel_rates == rec.channel_rates
    # CSV -> Parquet -> CSV by the command gives the original bytes' values.
    assert cli(["convert", str(nominal.source), "--out", str(tmp_path / "c.parquet")]) == 0
    assert cli(["convert", str(tmp_path / "c.parquet"), "--out", str(tmp_path / "c")]) == 0
    same_data(ac.read_record(tmp_path / "c").data, nominal.data)
    # A Parquet file without the record metadata is refused, not guessed at.
    nominal.data.to_parquet(tmp_path / "plain.parquet")
    with pytest.raises(ac.RecordError, match="plain.parquet: no 'alex-flight-record' schema metadata"):
        ac.read_record(tmp_path / "plain.parquet")


def test_convert_refuses_to_overwrite_its_input(nominal, tmp_path):
    ac.write_record(nominal, tmp_path / "a")
    before = digest([tmp_path / "a.csv", tmp_path / "a.json"])
    assert cli(["convert", str(tmp_path / "a.json"), "--out", str(tmp_path / "a")]) == 2
    assert digest([tmp_path / "a.csv", tmp_path / "a.json"]) == before


def test_convert_merges_metadata(nominal, tmp_path, capsys):
    card = tmp_path / "card.json"
    card.write_text(json.dumps({"maneuvers": [{"name": "all", "t_start": 0.0, "t_end": 120.0}], "pilot": "R2"}))
    assert cli(["convert", str(nominal.source), "--meta", str(card), "--out", str(tmp_path / "m")]) == 0
    rec = ac.read_record(tmp_path / "m")
    assert rec.maneuvers == [ac.Maneuver("all", 0.0, 120.0)] and rec.meta["pilot"] == "R2"
    assert rec.meta["camera"] == nominal.camera
    card.write_text(json.dumps({"maneuvers": [{"name": "late", "t_start": 100.0, "t_end": 130.0}]}))
    assert cli(["convert", str(nominal.source), "--meta", str(card), "--out", str(tmp_path / "n")]) == 2
    assert f"with {card}: field 'maneuvers[0].t_end': 130.0 s lies outside" in capsys.readouterr().err
    assert sorted(os.listdir(tmp_path)) == ["card.json", "m.csv", "m.json"]


@pytest.mark.parametrize("failing", ["csv", "json"])
def test_write_is_atomic(nominal, tmp_path, monkeypatch, failing):
    """A failure while writing either file, or while moving the second into place, leaves the
    old record (or nothing) and no temporary files."""
    from pathlib import Path
    real_write, real_replace = Path.write_text, os.replace

    def broken_write(self, text, *a, **kw):
        if f".out.{failing}." in self.name:
            real_write(self, text[: len(text) // 2], *a, **kw)
            raise OSError("disk full")
        return real_write(self, text, *a, **kw)

    def broken_replace(src, dst):
        if str(dst).endswith(f"out.{failing}"):
            raise OSError("replace failed")
        return real_replace(src, dst)

    for patch in ((Path, "write_text", broken_write), (os, "replace", broken_replace)):
        monkeypatch.setattr(*patch)
        with pytest.raises(OSError):
            ac.write_record(nominal, tmp_path / "out")
        monkeypatch.undo()
        assert os.listdir(tmp_path) == []
    ac.write_record(nominal, tmp_path / "out")
    old = digest([tmp_path / "out.csv", tmp_path / "out.json"])
    changed = ac.Record(nominal.data.assign(p=0.0), dict(nominal.meta, flight="changed"))
    for patch in ((Path, "write_text", broken_write), (os, "replace", broken_replace)):
        monkeypatch.setattr(*patch)
        with pytest.raises(OSError):
            ac.write_record(changed, tmp_path / "out")
        monkeypatch.undo()
        assert sorted(os.listdir(tmp_path)) == ["out.csv", "out.json"]
        assert {k: v[0] for k, v in digest([tmp_path / "out.csv", tmp_path / "out.json"]).items()} == \
               {k: v[0] for k, v in old.items()}


def test_invalid_record_is_not_written(nominal, tmp_path):
    rec = ac.Record(nominal.data, nominal.meta)
    rec.data.loc[10, "phi"] = 4.0     # edited in place after the record was made
    with pytest.raises(ac.RecordError, match="row 10, column 'phi'"):
        ac.write_record(rec, tmp_path / "bad")
    assert os.listdir(tmp_path) == []


# --------------------------------------------------------------------------- plain CSV import

def plain_export(nominal, path, n=400):
    """The first n rows in a logger's own names and units, ';'-separated, absolute time in ms."""
    d = nominal.data.iloc[:n]
    src = pd.DataFrame({
        "time_ms": 1.7e12 + 20.0 * np.arange(n),
        "left_in": d.delta_l / 0.0254, "right_in": d.delta_r / 0.0254,
        "roll_rate_dps": np.degrees(d.p),
        "Heading": np.degrees(d.psi),
        "alt_ft": -d.z_d / 0.3048,
        "gs_north_kt": d.vn / 0.5144444444444445,
        "acc_z_g": d.az / 9.80665,
        "twist_deg": np.degrees(d.psi_rel),
        "status": ["ok"] * n,
    })
    src.to_csv(path, sep=";", index=False, float_format="%.17g", na_rep="")
    return d


MAPPING = {"t": {"column": "time_ms", "unit": "ms"},
           "delta_l": {"column": "left_in", "unit": "in"}, "delta_r": {"column": "right_in", "unit": "in"},
           "p": {"column": "roll_rate_dps", "unit": "deg/s"}, "psi": {"column": "Heading", "unit": "deg"},
           "vn": {"column": "gs_north_kt", "unit": "kt"}, "az": {"column": "acc_z_g", "unit": "g"},
           "psi_rel": {"column": "twist_deg", "unit": "deg"}, "altitude_m": {"column": "alt_ft", "unit": "ft"}}


def test_csv_mapping_converts_units(nominal, tmp_path):
    d = plain_export(nominal, tmp_path / "log.csv")
    rec = ac.read_csv_mapped(tmp_path / "log.csv", MAPPING, delimiter=";",
                             meta={"channel_rate_hz": {"psi_rel": 25.0}})
    assert rec.rate_hz == 50.0 and rec.meta["time_offset_s"] == 1.7e9
    np.testing.assert_allclose(rec.t, d.t, atol=1e-6)
    for ours in ("delta_l", "delta_r", "p", "psi", "vn", "az", "psi_rel"):
        assert np.array_equal(np.isnan(rec.channel(ours)), np.isnan(d[ours].to_numpy())), ours
        np.testing.assert_allclose(rec.channel(ours), d[ours], rtol=1e-13, atol=1e-15, err_msg=ours)
    np.testing.assert_allclose(rec.channel("altitude_m"), -d.z_d, rtol=1e-13)
    assert list(rec.data["status"]) == ["ok"] * len(d)                 # unmapped columns kept
    # The same by the command, with a TOML mapping file; the result is a valid record pair.
    (tmp_path / "map.toml").write_text(
        'delimiter = ";"\n[meta]\nflight = "logger"\nchannel_rate_hz = {psi_rel = 25.0}\n[columns]\n' +
        "".join(f'{k} = {{column = "{v["column"]}", unit = "{v["unit"]}"}}\n' for k, v in MAPPING.items()))
    assert cli(["convert", str(tmp_path / "log.csv"), "--mapping", str(tmp_path / "map.toml"),
                "--out", str(tmp_path / "rec")]) == 0
    back = ac.read_record(tmp_path / "rec")
    assert back.name == "logger"
    same_data(back.data, rec.data)
    # Columns on the command line instead of a file.
    args = sum((["--column", f"{k}={v['column']}:{v['unit']}"] for k, v in MAPPING.items()), [])
    out = tmp_path / "r2.parquet"
    assert cli(["convert", str(tmp_path / "log.csv"), "--delimiter", ";", *args, "--out", str(out)]) == 0
    same_data(ac.read_record(out).data, rec.data)


@pytest.mark.parametrize("mapping, message", [
    ({"t": {"column": "time_ms", "unit": "fortnight"}}, "field 'columns.t.unit': unknown unit 'fortnight'"),
    ({"t": {"column": "time_ms", "unit": "ms"}, "psi": {"column": "Heading", "unit": "m"}},
     "'m' is a unit of length, but 'psi' needs a unit of angle"),
    ({"t": {"column": "time_ms", "unit": "ms"}, "delta_l": "nope"}, "no column 'nope' \\(mapped to 'delta_l'"),
    ({"delta_l": "left_in"}, "must be a table that maps at least 't'"),
    ({"t": {"column": "time_ms", "unit": "ms"}, "delta_l": "left_in"}, "missing required column\\(s\\) 'delta_r'"),
    ({**MAPPING, "psi": {"column": "roll_rate_dps", "unit": "deg"}},
     "log.csv: line 2, column 'roll_rate_dps' \\(as 'psi'\\): value .* outside the physical bounds"),
])
def test_csv_mapping_errors(nominal, tmp_path, mapping, message):
    plain_export(nominal, tmp_path / "log.csv", n=5)
    src = pd.read_csv(tmp_path / "log.csv", sep=";")
    src.loc[0, "roll_rate_dps"] = 500.0     # fine as a roll rate, but not as a heading in degrees
    src.to_csv(tmp_path / "log.csv", sep=";", index=False, float_format="%.17g")
    with pytest.raises(ac.RecordError, match=message):
        ac.read_csv_mapped(tmp_path / "log.csv", mapping, delimiter=";")


# --------------------------------------------------------------------------- validation

@pytest.fixture
def small(nominal, tmp_path):
    """A valid 1 s record (50 rows, video at 25 Hz) written to tmp_path/s.csv + s.json."""
    meta = dict(nominal.meta, maneuvers=[{"name": "trim", "t_start": 0.0, "t_end": 0.5}])
    ac.write_record(ac.Record(nominal.data.iloc[:50], meta), tmp_path / "s")
    return tmp_path / "s"


def edit_csv(stem, fn):
    lines = stem.with_suffix(".csv").read_text().splitlines()
    header = lines[0].split(",")
    rows = [l.split(",") for l in lines[1:]]
    header, rows = fn(header, rows) or (header, rows)
    stem.with_suffix(".csv").write_text("\n".join(",".join(r) for r in [header] + rows) + "\n")


def edit_meta(stem, fn):
    meta = json.loads(stem.with_suffix(".json").read_text())
    fn(meta)
    stem.with_suffix(".json").write_text(json.dumps(meta, indent=1))


def set_cell(row, column, value):
    def fn(header, rows):
        rows[row][header.index(column)] = value
    return fn


def drop_column(column):
    def fn(header, rows):
        k = header.index(column)
        return [h for i, h in enumerate(header) if i != k], [[v for i, v in enumerate(r) if i != k] for r in rows]
    return fn


def set_field(path, value):
    def fn(meta):
        *head, last = path
        d = meta
        for k in head:
            d = d[k]
        if value is KeyError:
            del d[last]
        else:
            d[last] = value
    return fn


CSV_CASES = {   # line L of the CSV holds row L-2
    "missing input": (drop_column("delta_r"), "s.csv: line 1: missing required column\\(s\\) 'delta_r'"),
    "time backwards": (set_cell(5, "t", "0.07"), "s.csv: line 7, column 't': time does not increase"),
    "time repeated": (set_cell(5, "t", "0.08"), "s.csv: line 7, column 't': time does not increase"),
    "time non-uniform": (set_cell(5, "t", "0.105"), "s.csv: line 7, column 't': non-uniform time"),
    "time NaN": (set_cell(3, "t", ""), "s.csv: line 5, column 't': missing time"),
    "time inf": (set_cell(3, "t", "inf"), "s.csv: line 5, column 't': non-finite time"),
    "attitude": (set_cell(8, "phi", "3.2"), "s.csv: line 10, column 'phi': value 3.2 outside the physical bounds"),
    "pitch": (set_cell(8, "theta", "-1.6"), "s.csv: line 10, column 'theta': value -1.6 outside"),
    "twist": (set_cell(8, "psi_rel", "-4"), "s.csv: line 10, column 'psi_rel': value -4.0 outside"),
    "stroke": (set_cell(2, "delta_l", "1.5"), "s.csv: line 4, column 'delta_l': value 1.5 outside"),
    "inf sample": (set_cell(2, "q", "-inf"), "s.csv: line 4, column 'q': non-finite value -inf"),
    "text sample": (set_cell(2, "q", "abc"), "s.csv: line 4, column 'q': not a number: 'abc'"),
    "off-rate sample": (set_cell(11, "xm", "0.01"), "s.csv: line 13, column 'xm': a sample on a row where "
                                                    "channel_rate_hz.xm = 25 Hz has none"),
    "truncated line": (lambda h, r: (h, r[:-1] + [r[-1][:7]]), "s.csv: line 51: 7 fields, but the header has 29"),
    "duplicate column": (lambda h, r: (h[:-1] + ["p"], r), "s.csv: line 1: column\\(s\\) 'p' appear more than once"),
}

META_CASES = {
    "format version": (set_field(["format"], "alex-flight-record/2"), "field 'format': unknown format version"),
    "format missing": (set_field(["format"], KeyError), "field 'format': missing"),
    "not a record": (set_field(["format"], "csv"), "field 'format': not a flight record format"),
    "rate missing": (set_field(["rate_hz"], KeyError), "field 'rate_hz': must be a positive number"),
    "rate negative": (set_field(["rate_hz"], -50), "field 'rate_hz': must be a positive number"),
    "rate wrong": (set_field(["rate_hz"], 100.0), "s.csv: line 3, column 't': non-uniform time"),
    "channel rate above": (set_field(["channel_rate_hz", "xm"], 100.0),
                           "field 'channel_rate_hz.xm': 100 Hz is above the row rate rate_hz = 50 Hz"),
    "channel rate not dividing": (set_field(["channel_rate_hz", "ym"], 20.0),
                                  "field 'channel_rate_hz.ym': 20 Hz does not divide the row rate"),
    "channel rate zero": (set_field(["channel_rate_hz", "ym"], 0), "field 'channel_rate_hz.ym': must be a positive"),
    "noise": (set_field(["noise_std", "p"], -0.1), "field 'noise_std.p': must be a number >= 0"),
    "camera missing": (set_field(["camera"], KeyError), "field 'camera': missing, but the record has marker pixel"),
    "camera key": (set_field(["camera", "fx"], KeyError), "field 'camera.fx': missing"),
    "camera model": (set_field(["camera", "model"], "fisheye"), "field 'camera.model': unknown camera model"),
    "camera width": (set_field(["camera", "width"], 640.5), "field 'camera.width': must be a positive integer"),
    "markers": (set_field(["markers_canopy_m"], [[0, 0, 0]] * 3), "field 'markers_canopy_m': must be 4 rows of 3"),
    "maneuver order": (set_field(["maneuvers", 0, "t_end"], 0.0), "field 'maneuvers\\[0\\].t_end': 0.0 is not after"),
    "maneuver span": (set_field(["maneuvers", 0, "t_end"], 5.0), "field 'maneuvers\\[0\\].t_end': 5.0 s lies outside"),
    "maneuver name": (set_field(["maneuvers", 0, "name"], 3), "field 'maneuvers\\[0\\].name': must be a string"),
}


@pytest.mark.parametrize("case", CSV_CASES)
def test_csv_errors_name_file_line_and_column(small, case):
    fn, message = CSV_CASES[case]
    edit_csv(small, fn)
    with pytest.raises(ac.RecordError, match=message):
        ac.read_record(small)


@pytest.mark.parametrize("case", META_CASES)
def test_json_errors_name_file_and_field(small, case):
    fn, message = META_CASES[case]
    edit_meta(small, fn)
    with pytest.raises(ac.RecordError, match=message) as e:
        ac.read_record(small)
    assert str(small) in str(e.value)


def test_malformed_json(small):
    text = small.with_suffix(".json").read_text()
    small.with_suffix(".json").write_text(text.replace('"vehicle": "alex",', '"vehicle": "alex",,'))
    line = next(i for i, l in enumerate(text.splitlines(), 1) if '"vehicle"' in l)
    with pytest.raises(ac.RecordError, match=f"s.json: line {line}, column \\d+: malformed JSON"):
        ac.read_record(small)
    small.with_suffix(".json").write_text(text.replace('"rate_hz": 50.0', '"rate_hz": NaN'))
    with pytest.raises(ac.RecordError, match="s.json: malformed JSON: non-standard JSON constant NaN"):
        ac.read_record(small)


def test_lenient_where_the_format_allows(small):
    """nan or empty fields, angles at +-pi, extra columns of any kind, unknown JSON keys."""
    def fn(header, rows):
        rows[0][header.index("psi")] = "3.14159265358979"
        rows[1][header.index("psi")] = "-3.1416"           # rounded past -pi: within the tolerance
        rows[2][header.index("p")] = "nan"
        rows[3][header.index("p")] = "NaN"
        return header + ["note"], [r + ["x" if i == 0 else ""] for i, r in enumerate(rows)]
    edit_csv(small, fn)
    edit_meta(small, set_field(["operator"], {"name": "DLR"}))
    rec = ac.read_record(small)
    assert len(rec.data) == 50 and np.isnan(rec.channel("p")[2:4]).all()
    assert rec.data["note"].iloc[0] == "x" and rec.meta["operator"] == {"name": "DLR"}


# --------------------------------------------------------------------------- figures

def png_image(path):
    from matplotlib.image import imread
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    img = imread(path)
    assert img.ndim == 3 and img.shape[0] >= 300 and img.shape[1] > 800
    assert img[..., :3].std() > 0.05          # not a blank canvas
    return img


@pytest.mark.parametrize("fig", ["relative-motion", "inputs", "sensors"])
def test_plot_command_writes_png(shared, tmp_path, fig):
    out = tmp_path / f"{fig}.png"
    assert cli(["plot", str(shared / DEV / "dev_nominal_train"), "--fig", fig, "--out", str(out)]) == 0
    png_image(out)
    assert os.listdir(tmp_path) == [out.name]


def test_relative_motion_overlays_records(shared, tmp_path):
    recs = [ac.read_record(shared / DEV / n) for n in ("dev_nominal_train", "dev_actuator_lag_train")]
    one = ac.plot_relative_motion(recs[0], tmp_path / "one.png")
    two = ac.plot_relative_motion(recs, tmp_path / "two.png")
    assert png_image(one).shape == png_image(two).shape
    assert one.read_bytes() != two.read_bytes()


def test_plot_needs_its_channels(nominal, tmp_path):
    bare = ac.Record(nominal.data[["t", "delta_l", "delta_r"]], {k: v for k, v in nominal.meta.items()
                                                                 if k not in ("camera", "markers_canopy_m")})
    with pytest.raises(ac.RecordError, match="none of the channels of figure 'relative-motion'"):
        ac.plot_relative_motion(bare, tmp_path / "x.png")
    assert os.listdir(tmp_path) == []
