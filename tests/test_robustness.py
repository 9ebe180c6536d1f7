"""Input handling (issue 17): typos in the files users write are refused, vague messages became
clear ones naming the file, field or option, a record given twice is refused, and outputs are
checked before the work and written all or nothing. The fuzzing campaign is tests/test_fuzz.py."""
import errno
import os
import re
import stat
import tomllib

import numpy as np
import pandas as pd
import pytest

import alexcore as ac
from alexcore.atomic import OutputError, prepare_output
from alexcore.records.cards import CardError, load_card
from alexcore.cli import main
from alexcore.mechanics.model import DATA_DIR, ModelFileError
from alexcore.records.record import RecordWarning, check_distinct

ALEX = (DATA_DIR / "alex.toml").read_text()


@pytest.fixture
def small(shared, tmp_path):
    """A valid 1 s record (50 rows) at tmp_path/s.csv + s.json."""
    rec = ac.read_record(shared / "flight-data/dev/dev_nominal_train")
    meta = dict(rec.meta, maneuvers=[{"name": "trim", "t_start": 0.0, "t_end": 0.5}])
    ac.write_record(ac.Record(rec.data.iloc[:50], meta), tmp_path / "s")
    return tmp_path / "s"


# --------------------------------------------------------------------------- typos in model files

def spoilt_model(tmp_path, old, new, count=1):
    assert old in ALEX
    path = tmp_path / "typo.toml"
    path.write_text(ALEX.replace(old, new, count))
    return path


@pytest.mark.parametrize("old, new, message", [
    ('axis = [1.0, 0.0, 0.0]\norigin = [0.0, -0.15, -0.25]', 'axsi = [1.0, 0.0, 0.0]\norigin = [0.0, -0.15, -0.25]',
     r"body\[1\] 'harness_l': unknown key 'axsi' \(did you mean 'axis'\?\)"),
    ('damping = "damp_harness"', 'dampnig = "damp_harness"',
     r"force\[0\] \(joint_spring_damper\): unknown key 'dampnig' \(did you mean 'damping'\?\)"),
    ("[[force]]", "[[forces]]", r"top level: unknown key 'forces' \(did you mean 'force'\?\)"),
    ("[[constraint]]", "[[constraints]]", r"top level: unknown key 'constraints' \(did you mean 'constraint'\?\)"),
    ('canopy = { origin', 'canopy = { orgin', r"frames.canopy: unknown key 'orgin'"),
    ('p = [0.0, -0.15, -0.65]', 'point = [0.0, -0.15, -0.65]', r"sites.strap_l: unknown key 'point'"),
    ('enabled = false\n# The actuator', 'enable = false\n# The actuator', r"\[actuator\]: unknown key 'enable'"),
    ('type = "hinge"', 'type = "hinje"', r"constraint\[0\] 'canopy_lines_r': unknown constraint type 'hinje'"),
    ('cd_psi2 = "relative', 'cd_psi = "relative', r"force\[8\] 'aerodynamics' \(parafoil_aero\): unknown key 'cd_psi'"),
    ('p = { frame = "canopy", p = [0.0, 0.0, 0.0] } }', 'p = { frame = "canopy", q = [0.0, 0.0, 0.0] } }',
     r"sites.canopy_cg.p: unknown key 'q'"),
    # wrong types name the body (or element) and the field
    ("mass = 100.0", 'mass = "heavy"', r"body\[0\] 'capsule'.mass: must be a finite number, got 'heavy'"),
    ("mass = 13.1", "mass = true", r"body\[7\] 'canopy'.mass: must be a finite number, got True"),
    ('joint = "free"', "joint = 3", r"body\[0\] 'capsule'.joint: must be a string, got 3"),
    ("origin = [0.0, 0.0, 0.0]", 'origin = [0.0, "a", 0.0]', r"body\[0\] 'capsule'.origin must be three finite"),
    ("inertia = [4.17, 15.1, 15.1]", "inertia = [4.17, 15.1]", r"body\[0\] 'capsule'.inertia must be 3 finite"),
    ("damp_harness = 3.0", 'damp_harness = "3"', r"parameters.damp_harness: must be a finite number"),
    ('dof = 0 ', 'dof = "x" ', r"force\[1\].dof must be an integer"),
    ('type = "point_spring_damper"\nenabled = false', 'type = "point_spring_damper"\nenabled = "no"',
     r"force\[7\] 'slider_spring'.enabled: must be true or false, got 'no'"),
    ('atmosphere = "constant"', 'atmosphere = "mars"', r"atmosphere: 'mars' is not one of constant, isa"),
    ('input = "delta_l"', "input = 1", r"force\[5\] 'control_line_l'.input: must be a string"),
])
def test_model_typos_and_wrong_types_name_file_table_and_key(tmp_path, old, new, message):
    path = spoilt_model(tmp_path, old, new)
    with pytest.raises(ModelFileError, match=message) as e:
        ac.load_system(path)
    assert str(e.value).startswith(f"{path}: ")


def test_model_file_not_utf8_is_named(tmp_path):
    path = tmp_path / "m.toml"
    path.write_bytes(ALEX.encode("utf-16"))
    with pytest.raises(ModelFileError, match=f"{re.escape(str(path))}: not a UTF-8 text file"):
        ac.load_model(path)


def test_model_dict_with_arrays_still_loads():
    """Dicts made in Python (not TOML) may hold tuples and numpy arrays."""
    raw = tomllib.loads(ALEX)
    raw["body"][0]["origin"] = np.zeros(3)
    raw["model"]["gravity"] = (0.0, 0.0, 9.81)
    assert ac.load_system(raw).model.nbodies == 8


def test_card_and_mapping_typos(tmp_path):
    card = tmp_path / "c.toml"
    card.write_text('[card]\nduration_s = 5.0\n[[segments]]\nname = "s"\nkind = "trim"\nt_start = 0.0\nt_end = 5.0\n')
    with pytest.raises(CardError, match=r"c.toml: top level: unknown key 'segments' \(did you mean 'segment'\?\)"):
        load_card(card)
    card.write_text('[card]\nduraton_s = 5.0\n')
    with pytest.raises(CardError, match=r"\[card\]: unknown key 'duraton_s' \(did you mean 'duration_s'\?\)"):
        load_card(card)
    mapping = tmp_path / "m.toml"
    mapping.write_text('rate = 50.0\n[columns]\nt = "time"\n')
    with pytest.raises(ac.RecordError, match=r"m.toml: top level: unknown key 'rate' \(did you mean 'rate_hz'\?\)"):
        ac.load_mapping(mapping)


def test_record_json_misspelt_key_warns_other_keys_are_kept(small):
    meta = small.with_suffix(".json")
    text = meta.read_text()
    meta.write_text(text.replace('"noise_std"', '"noise_sdt"'))
    with pytest.warns(RecordWarning, match=r"s.json: field 'noise_sdt': .*did you mean 'noise_std'"):
        rec = ac.read_record(small)
    assert "noise_sdt" in rec.meta and rec.noise_std == {}
    meta.write_text(text.replace('"noise_std"', '"logger_serial": "A7", "noise_std"'))
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert ac.read_record(small).meta["logger_serial"] == "A7"


# --------------------------------------------------------------------------- vague messages made clear

@pytest.mark.parametrize("which", ["csv", "json"])
@pytest.mark.parametrize("content", [bytes(range(256)) * 3, "t,delta_l,delta_r\n0,0,0\n".encode("utf-16")])
def test_binary_or_utf16_record_names_the_file(small, which, content):
    path = small.with_suffix(f".{which}")
    path.write_bytes(content)
    with pytest.raises(ac.RecordError, match=f"{re.escape(str(path))}: not UTF-8 text"):
        ac.read_record(small)


def test_binary_mapped_csv_names_the_file(tmp_path):
    path = tmp_path / "log.csv"
    path.write_bytes(b"time,x\n0,1\n" + bytes(range(128, 256)))
    with pytest.raises(ac.RecordError, match=f"{re.escape(str(path))}: not UTF-8 text"):
        ac.read_csv_mapped(path, {"t": "time"})


def test_all_nan_channel_is_called_empty(small):
    rec = ac.read_record(small)
    empty = ac.Record(rec.data.assign(p=np.nan), rec.meta)
    with pytest.raises(ac.RecordError, match=r"channel\(s\) 'p' hold no sample at all \(every row empty or nan\)"):
        ac.require_channels(empty, ["p"])


def test_unknown_unit_in_column_mapping(small, tmp_path, capsys):
    assert main(["convert", str(small.with_suffix(".csv")), "--column", "t=t:fortnights", "--out",
                 str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "--column 't=t:fortnights': unknown unit 'fortnights'" in err and "known: s, ms" in err
    assert not (tmp_path / "o.csv").exists()
    assert main(["convert", str(small.with_suffix(".csv")), "--column", "t=t:ms", "--out", str(tmp_path / "o"),
                 "--rate", "50"]) == 2   # a known unit: read as such (t in ms is then not at 50 Hz)
    assert "line 3, column 't'" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["--card", "trim", "--duration", "1e9"], r"argument --duration: duration must be a number of seconds in \(0, 3600\]"),
    (["--card", "trim", "--duration", "-5"], r"argument --duration: .*got -5.0"),
    (["--card", "trim", "--duration", "nan"], r"argument --duration: .*got nan"),
    (["--card", "trim", "--duration", "inf"], r"argument --duration: .*got inf"),
    (["--card", "trim", "--duration", "ten"], r"argument --duration: invalid float value: 'ten'"),
    (["--card", "trim", "--seed", "-1"], r"argument --seed: seed must be an integer >= 0, got -1"),
    (["--card", "trim", "--seed", "1.5"], r"argument --seed: invalid int value: '1.5'"),
    (["--card", "trim", "--heading", "nan"], r"argument --heading: must be a finite number, got 'nan'"),
])
def test_simulate_arguments_name_the_option(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as e:
        main(["simulate", *argv, "--out", str(tmp_path / "x")])
    assert e.value.code == 2
    assert re.search(message, capsys.readouterr().err)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("argv, message", [
    (["convert", "x", "--out", "y", "--rate", "0"], r"argument --rate: must be a positive number, got '0'"),
    (["convert", "x", "--out", "y", "--rate", "nan"], r"argument --rate: must be a positive number, got 'nan'"),
    (["demo", "--offset", "inf"], r"argument --offset: must be a finite number, got 'inf'"),
])
def test_numeric_options_name_the_option(capsys, argv, message):
    with pytest.raises(SystemExit):
        main(argv)
    assert re.search(message, capsys.readouterr().err)


def test_simulate_negative_duration_with_inputs_is_refused(small, tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--inputs", str(small), "--duration", "-5", "--out", str(tmp_path / "x")])
    assert "argument --duration" in capsys.readouterr().err
    with pytest.raises(ValueError, match="duration must be"):
        ac.simulate_record(ac.read_record(small), duration=-5.0, progress=None)
    with pytest.raises(ValueError, match="seed must be an integer >= 0"):
        ac.simulate_record("trim", seed=-1, progress=None)


@pytest.fixture(scope="module")
def tree():
    m = ac.alex_model()
    return m, m.create_data(), ac.neutral(m), np.zeros(m.nv)


@pytest.mark.parametrize("call, message", [
    (lambda m, d, q, z: ac.rnea(m, d, q, z.reshape(-1, 1), z), r"v must be a vector of nv = 19 numbers, got an array of shape \(19, 1\)"),
    (lambda m, d, q, z: ac.rnea(m, d, "q", z, z), r"q must be a vector of nq = 22 numbers, got 'q'"),
    (lambda m, d, q, z: ac.rnea(m, d, q, z, z, np.zeros(6)), r"fext must be an \(nbodies = 8\) x 6 array"),
    (lambda m, d, q, z: ac.rnea(m, None, q, z, z), r"data must be an alexcore.Data"),
    (lambda m, d, q, z: ac.crba(m, d, [[0.0] * 22]), r"q must be a vector of nq = 22 numbers, got an array of shape \(1, 22\)"),
    (lambda m, d, q, z: ac.aba(m, d, q, z, {"tau": 1}), r"tau must be a vector of nv = 19 numbers"),
    (lambda m, d, q, z: ac.aba("alex", d, q, z, z), r"model must be an alexcore.Model, got 'alex'"),
    (lambda m, d, q, z: ac.point_position(d, 0, [1.0, 2.0]), r"point must be 3 numbers"),
    (lambda m, d, q, z: ac.body_jacobian(m, d, "canopy"), r"body must be an integer body index, got 'canopy'"),
    (lambda m, d, q, z: ac.integrate(m, q, np.zeros((2, 2))), r"v must be a vector of nv = 19 numbers"),
    (lambda m, d, q, z: ac.Data("alex"), r"model must be an alexcore.Model, got 'alex'"),
    (lambda m, d, q, z: ac.Data(None), r"model must be an alexcore.Model, got None"),
    (lambda m, d, q, z: ac.ModelBuilder().add_body("b", "world", "revolute", np.eye(3), np.zeros(3), "heavy",
                                                   np.zeros(3), np.eye(3)), r"mass must be a number \[kg\], got 'heavy'"),
    (lambda m, d, q, z: ac.ModelBuilder().add_body("b", "world", "revolute", np.eye(3), np.zeros(2), 1.0,
                                                   np.zeros(3), np.eye(3)), r"placement_t must be 3 numbers"),
    (lambda m, d, q, z: ac.ModelBuilder().add_body(7, "world", "revolute", np.eye(3), np.zeros(3), 1.0,
                                                   np.zeros(3), np.eye(3)), r"name must be a name, got 7"),
    (lambda m, d, q, z: ac.ModelBuilder().add_body("b", "world", "revolute", np.eye(3), np.zeros(3), 1.0,
                                                   np.zeros(3), np.eye(3), axis=np.eye(3)), r"axis must be 3 numbers"),
    (lambda m, d, q, z: ac.ModelBuilder().set_gravity([0.0, 9.81]), r"gravity must be 3 numbers"),
])
def test_multibody_arguments_raise_model_error(tree, call, message):
    with pytest.raises(ac.ModelError, match=message):
        call(*tree)


def test_multibody_good_calls_unchanged(tree):
    m, d, q, z = tree
    assert np.array_equal(ac.rnea(m, d, q, z, z), ac._core.rnea(m, d, q, z, z))
    assert ac.crba(m, d, q).shape == (m.nv, m.nv)
    b = ac.ModelBuilder()
    assert b.add_body("b", "world", "revolute", np.eye(3), np.zeros(3), 1.0, np.zeros(3), np.eye(3)) == 0


# --------------------------------------------------------------------------- the same record twice

def test_check_distinct_refuses_a_record_given_twice(small, tmp_path):
    copy = tmp_path / "copy"
    for suffix in (".csv", ".json"):
        copy.with_suffix(suffix).write_bytes(small.with_suffix(suffix).read_bytes())
    other = tmp_path / "other"
    rec = ac.read_record(small)
    ac.write_record(ac.Record(rec.data.assign(p=rec.data["p"] + 1e-3), rec.meta), other)
    check_distinct([small], [other])   # distinct: no error
    check_distinct([small, other])
    with pytest.raises(ac.RecordError, match=r"training record .*s.csv is the same file as training record .*s.csv"):
        check_distinct([small, small.with_suffix(".csv")])
    with pytest.raises(ac.RecordError, match=r"hold-out record .*s.csv is the same file as training record"):
        check_distinct([small], [small])
    with pytest.raises(ac.RecordError, match=r"hold-out record .*copy.csv has the same samples as training record"):
        check_distinct([small], [copy])
    with pytest.raises(ac.RecordError, match=r"sqrt\(2\) too small"):
        check_distinct([small, copy])
    with pytest.raises(ac.RecordError, match="same samples"):   # records in memory: by their samples
        check_distinct([rec], [ac.Record(rec.data.copy(), dict(rec.meta))])
    ac.write_record(rec, tmp_path / "copy.parquet")
    crlf = tmp_path / "crlf"
    crlf.with_suffix(".csv").write_bytes(small.with_suffix(".csv").read_bytes().replace(b"\n", b"\r\n"))
    crlf.with_suffix(".json").write_bytes(small.with_suffix(".json").read_bytes())
    for twin in (tmp_path / "copy.parquet", crlf):
        with pytest.raises(ac.RecordError, match="has the same samples as training record"):
            check_distinct([small], [twin])


def test_cpp_text_formats_refuse_unknown_keys():
    text = ac.serialize_system(ac.load_system().system)
    with pytest.raises(ac.ModelError, match="line 5: expected 'parent', got 'dampnig'"):
        ac.deserialize_system(text.replace("  parent", "  dampnig", 1))
    with pytest.raises(ac.ModelError, match="unknown force element type 'joint_spring_dampr'"):
        ac.deserialize_system(text.replace("joint_spring_damper", "joint_spring_dampr", 1))


def test_fit_refuses_a_record_given_twice_before_any_work(small, monkeypatch):
    from alexcore.fitting import flight_fit as fitting
    monkeypatch.setattr(fitting.Flight, "build", lambda *a, **k: pytest.fail("built the model"))
    with pytest.raises(ac.RecordError, match="same file"):
        fitting.fit_records([small], params=["Cnda"], holdout=[small], progress=False)
    with pytest.raises(ac.RecordError, match="same file"):
        fitting.fit_records([small, small], params=["Cnda"], progress=False)


# --------------------------------------------------------------------------- outputs

def test_prepare_output(tmp_path, monkeypatch):
    (tmp_path / "f").write_text("x")
    cases = [("", False, "empty name"), ("  ", True, "empty name"), (tmp_path, False, "is a directory"),
             (f"{tmp_path}/", False, "names a directory"), (tmp_path / "f", True, "is a file, but a directory"),
             (tmp_path / "f" / "o.csv", False, f"'{tmp_path / 'f'}' is a file, not a directory"),
             (tmp_path / "f" / "sub", True, "is a file, not a directory"),
             ("/proc/alexcore.csv", False, "cannot write in '/proc'")]
    for dest, directory, message in cases:
        with pytest.raises(OutputError, match=re.escape(message)):
            prepare_output(dest, directory=directory)
    assert prepare_output(tmp_path / "a" / "b" / "o.csv") == tmp_path / "a" / "b" / "o.csv"
    assert (tmp_path / "a" / "b").is_dir() and not (tmp_path / "a" / "b" / "o.csv").exists()
    assert prepare_output(tmp_path / "d" / "e", directory=True).is_dir()
    assert list((tmp_path / "a" / "b").iterdir()) == []   # the write test leaves nothing

    def read_only(*a, **k):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))
    monkeypatch.setattr("tempfile.TemporaryFile", read_only)
    with pytest.raises(OutputError, match="cannot write in .*Read-only file system"):
        prepare_output(tmp_path / "o.csv")


@pytest.mark.parametrize("argv", [
    ["simulate", "--card", "trim", "--out", ""],
    ["simulate", "--card", "trim", "--out", "{dir}/"],
    ["simulate", "--card", "trim", "--out", "{file}/x"],
    ["convert", "{rec}", "--out", ""],
    ["convert", "{rec}", "--out", "{dir}/"],
    ["fit", "{rec}", "--out", "{file}"],
    ["study", "rigid", "--out", "{file}"],
    ["reconstruct", "{rec}", "--out", "{file}"],
    ["modes", "--json", "{dir}"],
    ["plot", "{rec}", "--out", "{dir}"],
    ["plot", "{rec}", "--out", ""],
    ["track", "nope.mp4", "--record", "{rec}.json", "--out", "{dir}"],
    ["track", "nope.mp4", "--record", "{rec}.json", "--out", "{dir}/t.csv", "--plot", "{file}/t.png"],
])
def test_commands_check_outputs_before_the_work(small, tmp_path, capsys, monkeypatch, argv):
    """A bad --out fails at once with a message naming it (not a temporary file), before any work."""
    import alexcore.mechanics.flight
    monkeypatch.setattr(alexcore.mechanics.flight.Flight, "build", lambda *a, **k: pytest.fail("started the work"))
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file").write_text("x")
    (tmp_path / "dir").mkdir()
    names = dict(rec=small, dir=tmp_path / "dir", file=tmp_path / "file")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    assert main([a.format(**names) for a in argv]) == 2
    err = capsys.readouterr().err
    assert "error: " in err and ".tmp" not in err, err
    assert re.search(r"empty name|no file name|names a directory|is a directory|is a file", err), err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


@pytest.mark.parametrize("argv, message", [
    (["convert", "{csv}", "--mapping", "", "--out", "{dir}/o"], "mapping file '': empty name"),
    (["convert", "{rec}", "--meta", "", "--out", "{dir}/o"], "JSON file '': empty name"),
    (["convert", "{csv}", "--column", "t=t", "--delimiter", "", "--out", "{dir}/o"], "the delimiter must be one character"),
    (["simulate", "--inputs", "", "--out", "{dir}/o"], "record '': empty name"),
    (["modes", "--json", ""], "output '': empty name"),
    (["info", "--model", ""], "model file '': empty name"),
    (["reconstruct", ""], "record '': empty name"),
    (["reconstruct", "x", "--data", ""], "--data '': empty name"),
    (["track", "v.mp4", "--record", "{rec}.json", "--out", "{dir}/t.csv", "--plot", ""], "output '': empty name"),
])
def test_an_empty_name_is_refused_not_read_as_absent(small, tmp_path, capsys, argv, message):
    """'' used to be taken for a missing option (the built-in model, no mapping, no plot)."""
    names = dict(rec=small, csv=small.with_suffix(".csv"), dir=tmp_path)
    assert main([a.format(**names) for a in argv]) == 2
    assert message in capsys.readouterr().err


def test_commands_create_missing_output_directories(small, tmp_path):
    assert main(["convert", str(small), "--out", str(tmp_path / "new" / "deeper" / "r")]) == 0
    assert (tmp_path / "new" / "deeper" / "r.csv").is_file()
    assert main(["plot", str(small), "--out", str(tmp_path / "figs" / "p.png")]) == 0
    assert (tmp_path / "figs" / "p.png").is_file()


def fake_track(video, meta, progress=None):
    return pd.DataFrame({"t": [0.0, 0.04], "xm": [0.0, 0.1], "ym": [0.0, 0.0], "psi_rel": [0.0, 0.01],
                         "quality": [0, 0], "reprojection_px": [0.1, 0.2], "pair_dpsi": [0.0, 0.001]})


def test_track_outputs_all_or_nothing_with_ordinary_mode(small, tmp_path, monkeypatch):
    import alexcore.reconstruction.video
    import alexcore.reports.video
    monkeypatch.setattr(alexcore.reconstruction.video, "track", fake_track)
    argv = ["track", "v.mp4", "--record", str(small.with_suffix(".json")), "--out", str(tmp_path / "t.csv"),
            "--plot", str(tmp_path / "t.png")]

    def disk_full(df, path):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(alexcore.reports.video, "plot_track", disk_full)
    assert main(argv) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv", "s.json"]   # no t.csv, no temporaries
    monkeypatch.undo()
    monkeypatch.setattr(alexcore.reconstruction.video, "track", fake_track)
    old = os.umask(0o022)
    try:
        assert main(argv) == 0
    finally:
        os.umask(old)
    for name in ("t.csv", "t.png"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644, name
    assert pd.read_csv(tmp_path / "t.csv")["xm"].tolist() == [0.0, 0.1]


def test_reconstruction_outputs_all_or_nothing(shared, tmp_path, monkeypatch):
    """A move failing after two of the four files were moved in leaves none of them."""
    result = ac.reconstruct("dev_steady_wind_train", data_dir=shared / "flight-data/dev")
    replace, calls = os.replace, []

    def third_move_fails(src, dst):
        calls.append(dst)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        replace(src, dst)
    monkeypatch.setattr(os, "replace", third_move_fails)
    with pytest.raises(OSError):
        ac.write_reconstruction(result, tmp_path / "out")
    assert list((tmp_path / "out").iterdir()) == []   # no CSV or JSON without the report and plot, no temporaries


def test_simulate_with_heading_runs(tmp_path):
    import json
    assert main(["simulate", "--card", "trim", "--duration", "1", "--heading", "90", "--out", str(tmp_path / "h")]) == 0
    truth = json.loads((tmp_path / "h.truth.json").read_text())
    assert truth["derived"]["heading0_rad"] == pytest.approx(np.pi / 2)
