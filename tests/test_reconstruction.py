"""Flight-path reconstruction (EKF + RTS) on the dev records: wind from the
steady-wind records, no wind on the nominal ones, injected IMU biases and
scale factors recovered within their reported uncertainty, consistency of
the smoothed channels with the sensors, missing samples, malformed input."""
import hashlib
import json
import math
import shutil

import numpy as np
import pandas as pd
import pytest

import alexcore as ac
from alexcore import cli

GYRO, ACCEL = ["p", "q", "r"], ["ax", "ay", "az"]


@pytest.fixture
def dev(shared):
    return shared / "flight-data" / "dev"


def truth_wind(dev, name):
    """Wind NED (N, E) from the record's truth file (tests only)."""
    truth = json.loads((dev / f"{name}.truth.json").read_text())
    for e in truth["effects"]:
        if e["name"] == "steady_wind":
            speed, frm = e["params"]["speed_ms"], math.radians(e["params"]["from_deg"])
            return np.array([-speed * math.cos(frm), -speed * math.sin(frm)])
    return np.zeros(2)


def copy_record(dev, name, tmp_path, change):
    """A copy of a dev record in tmp_path, its samples passed through change(frame)."""
    frame = pd.read_csv(dev / f"{name}.csv")
    change(frame)
    frame.to_csv(tmp_path / f"{name}.csv", index=False, float_format="%.10g")
    shutil.copy(dev / f"{name}.json", tmp_path / f"{name}.json")
    return tmp_path / f"{name}.csv"


@pytest.mark.parametrize("name", ["dev_steady_wind_train", "dev_steady_wind_holdout",
                                  "dev_nominal_train", "dev_nominal_holdout"])
def test_wind_recovered(dev, name):
    r = ac.reconstruct(dev / f"{name}.csv")
    true = truth_wind(dev, name)
    est = np.array([r.wind["n"], r.wind["e"]])
    # Tolerance: 0.5 m/s on the vector, and the reported 1-sigma must explain the error within 3 sigma.
    assert np.linalg.norm(est - true) < 0.5, (est, true)
    assert np.all(np.abs(est - true) < 3 * np.array([r.wind["std_n"], r.wind["std_e"]]) + 0.05)
    if np.linalg.norm(true) > 0:
        frm = math.degrees(math.atan2(-true[1], -true[0])) % 360
        assert abs((r.wind["from_deg"] - frm + 180) % 360 - 180) < 10
        assert abs(r.wind["speed"] - np.linalg.norm(true)) < 0.5
    # The smoothed wind is steady over the record, as the truth is.
    assert r.states["wind_e"].std() < 0.2 and r.states["wind_n"].std() < 0.2
    # The airspeed is a parafoil's (trim about 9.5 m/s, braked about 8).
    assert 7.0 < r.airspeed["min"] < r.airspeed["mean"] < r.airspeed["max"] < 11.0


def test_channels_consistent_with_sensors(dev):
    r = ac.reconstruct("dev_nominal_train", data_dir=dev)
    noise = r.meta["noise_std"]
    for c, res in r.residuals.items():
        # The smoothed channel follows the signal and leaves the sensor noise as residual.
        assert 0.8 * noise[c] < res["rms"] < 1.1 * noise[c], (c, res)
        st = r.innovation_stats[c]
        assert st["count"] == len(r.channels) and st["rejected"] == 0
        assert 0.85 < st["normalized_rms"] < 1.15, (c, st)
        assert abs(st["mean"]) < 0.2 * st["rms"], (c, st)  # unbiased
    # No biases in the dev records: the estimates are zero within 3 sigma.
    for c, (v, s) in r.biases.items():
        assert abs(v) < 3 * s, (c, v, s)
    assert set(r.biases) == set(GYRO + ACCEL) and r.scale_factors == {}
    # Corrected IMU = measured - bias (no scale factors estimated).
    measured = pd.read_csv(dev / "dev_nominal_train.csv")
    for c in GYRO + ACCEL:
        np.testing.assert_allclose(r.channels[c], measured[c] - r.states[f"bias_{c}"], atol=1e-12)


# The `imu_bias` effect of shared/alex-reference (section 5), and scale factors of a few per cent.
BIAS = {"p": 0.010, "q": -0.008, "r": 0.012, "ax": 0.15, "ay": -0.10, "az": 0.20}
SCALE = {"p": 0.02, "q": -0.01, "r": 0.015, "ax": 0.01, "ay": -0.01, "az": 0.005}


@pytest.mark.parametrize("name", ["dev_steady_wind_holdout", "dev_nominal_train"])
@pytest.mark.parametrize("scale_factors", [False, True])
def test_injected_imu_errors_recovered(dev, tmp_path, name, scale_factors):
    def corrupt(frame):
        for c in GYRO + ACCEL:
            frame[c] = (1 + (SCALE[c] if scale_factors else 0.0)) * frame[c] + BIAS[c]

    path = copy_record(dev, name, tmp_path, corrupt)
    options = {"estimate_scale_factors": scale_factors}
    r = ac.reconstruct(path, options)
    # The record's own apparent IMU errors (zero in truth; see docs/reconstruction.md
    # for the apparent ay scale factor of card A) add to the injected ones.
    clean = ac.reconstruct(dev / f"{name}.csv", options)
    for c in GYRO + ACCEL:
        v, s = r.biases[c]
        assert abs(v - clean.biases[c][0] - BIAS[c]) < 3 * s, (c, v, s)
        if scale_factors:
            v, s = r.scale_factors[c]
            assert abs(v - clean.scale_factors[c][0] - SCALE[c]) < 3 * s, (c, v, s)
    # The well-observed ones are also tight: gyro biases to 5 %, horizontal accel biases to 10 %.
    for c in GYRO + ["ax", "ay"]:
        assert abs(r.biases[c][0] - BIAS[c]) < (0.05 if c in GYRO else 0.1) * abs(BIAS[c])
    if scale_factors:  # az ~ -9.81 throughout: its bias and scale factor are one thing to the data
        assert r.correlations["bias_az/scale_az"] > 0.9
        assert r.biases["az"][1] > 10 * r.biases["ay"][1]
    else:
        assert not any("az" in pair for pair in r.correlations)
    if not scale_factors:  # without scale factors the dev records' biases are zero within 3 sigma
        assert all(abs(v - BIAS[c]) < 3 * s for c, (v, s) in r.biases.items()), r.biases
    # The corrected IMU matches the clean record's IMU.
    measured = pd.read_csv(dev / f"{name}.csv")
    for c in GYRO:
        assert np.sqrt(np.mean((r.channels[c] - measured[c]) ** 2)) < 2e-3
    true = truth_wind(dev, name)
    assert np.linalg.norm([r.wind["n"] - true[0], r.wind["e"] - true[1]]) < 0.5


def test_missing_samples(dev, tmp_path):
    rows = np.arange(6001)

    def drop(frame):
        gps = ["x_n", "y_e", "z_d", "vn", "ve", "vd"]
        frame.loc[rows % 5 != 0, gps] = np.nan          # GPS at 10 Hz
        frame.loc[1000:1100, gps] = np.nan              # a 2 s GPS outage
        frame.loc[2000:2010, GYRO + ACCEL] = np.nan     # an IMU dropout
        frame.loc[3000:3050, ["phi", "theta", "psi"]] = np.nan
        frame.loc[4000, "ay"] = np.nan                  # a single missing channel

    path = copy_record(dev, "dev_steady_wind_train", tmp_path, drop)
    text = path.read_text()
    assert ",," in text  # missing samples are empty fields
    r = ac.reconstruct(path)
    frame = pd.read_csv(path)
    for c, st in r.innovation_stats.items():
        if c in frame:
            assert st["count"] == frame[c].notna().sum(), c
    nav = r.channels[["phi", "theta", "psi", "x_n", "y_e", "z_d", "vn", "ve", "vd"]]
    assert nav.notna().all().all()  # the smoother fills every sample
    assert r.channels.loc[2000:2010, GYRO].isna().all().all()  # no IMU samples are invented
    # Across the outage the trajectory stays close to the (hidden) GPS of the original.
    orig = pd.read_csv(dev / "dev_steady_wind_train.csv")
    err = np.hypot(r.channels.loc[1000:1100, "x_n"] - orig.loc[1000:1100, "x_n"],
                   r.channels.loc[1000:1100, "y_e"] - orig.loc[1000:1100, "y_e"])
    assert err.max() < 2.0
    assert np.linalg.norm([r.wind["n"], r.wind["e"] - 4.0]) < 0.5


def test_gps_glitch_rejected_by_the_gate(dev, tmp_path):
    def glitch(frame):
        frame.loc[3000:3004, "x_n"] += 40.0
        frame.loc[4000, "vn"] += 5.0

    path = copy_record(dev, "dev_steady_wind_train", tmp_path, glitch)
    clean = ac.reconstruct(dev / "dev_steady_wind_train.csv").channels
    for gate in (6.0, 0.0):
        r = ac.reconstruct(path, {"innovation_gate": gate})
        err = max(np.abs(r.channels.loc[2990:3010, "x_n"] - clean.loc[2990:3010, "x_n"]).max(),
                  np.abs(r.channels.loc[3990:4010, "vn"] - clean.loc[3990:4010, "vn"]).max())
        if gate:
            assert r.innovation_stats["x_n"]["rejected"] == 5
            assert r.innovation_stats["vn"]["rejected"] == 1
            assert sum(st["rejected"] for st in r.innovation_stats.values()) == 6
            assert err < 0.02  # as if the glitch samples were missing
        else:  # without the gate the glitch drags the trajectory
            assert r.innovation_stats["x_n"]["rejected"] == 0
            assert err > 0.2


def test_malformed_input_clear_errors(dev, tmp_path):
    frame = pd.read_csv(dev / "dev_nominal_train.csv").head(500)
    meta = json.loads((dev / "dev_nominal_train.json").read_text())
    with pytest.raises(ac.ModelError, match="missing column.*vd"):
        ac.reconstruct((frame.drop(columns=["vd"]), meta))
    bad = frame.astype(object)
    bad.loc[42, "q"] = "abc"
    with pytest.raises(ac.ModelError, match="column 'q' data row 43 is not a number"):
        ac.reconstruct((bad, meta))
    gap = frame.drop(index=[100])
    with pytest.raises(ac.ModelError, match="not uniformly spaced"):
        ac.reconstruct((gap, meta))
    none = frame.copy()
    none[["phi", "theta", "psi"]] = np.nan
    with pytest.raises(ac.ModelError, match="phi theta psi.*no complete sample"):
        ac.reconstruct((none, meta))
    with pytest.raises(ac.ModelError, match="not found"):
        ac.reconstruct(tmp_path / "no_such_record")
    with pytest.raises(ac.ModelError, match="unknown reconstruction option"):
        ac.reconstruct((frame, meta), {"wind_wlak": 0.1})
    with pytest.raises(ac.ModelError, match="wind_walk must be >= 0"):
        ac.reconstruct((frame, meta), {"wind_walk": -0.1})
    with pytest.raises(ac.ModelError, match="position_noise must be positive"):
        ac.reconstruct((frame, meta), noise_std={"y_e": 0.0})
    (tmp_path / "broken.csv").write_text("t,p\n0,1\n")
    (tmp_path / "broken.json").write_text("{not json")
    with pytest.raises(ac.ModelError, match="broken.json: line 1, column 2: malformed JSON"):
        ac.reconstruct(tmp_path / "broken.csv")
    assert cli.main(["reconstruct", str(tmp_path / "broken.csv"), "--out", str(tmp_path)]) == 2
    # The inputs are left as they were.
    assert "vd" in frame and frame.loc[42, "q"] != "abc"


def test_cli_writes_report_record_and_plot(dev, tmp_path, capsys):
    src = dev / "dev_steady_wind_train.csv"
    before = hashlib.sha256(src.read_bytes()).hexdigest()
    assert cli.main(["reconstruct", "dev_steady_wind_train", "--data", str(dev), "--out", str(tmp_path)]) == 0
    assert hashlib.sha256(src.read_bytes()).hexdigest() == before
    assert "wind" in capsys.readouterr().out
    report = json.loads((tmp_path / "dev_steady_wind_train_reconstruction.json").read_text())
    assert abs(report["wind"]["e"] - 4.0) < 0.5 and set(report["biases"]) == set(GYRO + ACCEL)
    assert (tmp_path / "dev_steady_wind_train_reconstruction.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The reconstructed record is a record of the same format, and reconstructs to the same wind.
    out = tmp_path / "dev_steady_wind_train_reconstructed.csv"
    orig, rec = pd.read_csv(src), pd.read_csv(out)
    assert list(rec.columns) == list(orig.columns) and len(rec) == len(orig)
    pd.testing.assert_series_equal(rec["u1"], orig["u1"])  # untouched channels kept, gaps included
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["format"] == "alex-flight-record/1" and meta["noise_std"]["x_n"] < 0.5
    again = ac.reconstruct(out)
    assert abs(again.wind["e"] - report["wind"]["e"]) < 0.2
    assert not list(tmp_path.glob(".*tmp*"))


def test_core_matches_independent_numpy_filter(dev):
    """The C++ filter + smoother against tests/reference_reconstruction.py
    (same model, numpy + scipy Rotation) on a 30 s segment with gaps."""
    import reference_reconstruction as ref
    frame = pd.read_csv(dev / "dev_steady_wind_train.csv").head(1500)
    frame.loc[frame.index % 5 != 0, ["x_n", "y_e", "z_d"]] = np.nan
    frame.loc[700:720, ["p", "q", "r"]] = np.nan
    frame.loc[900:950, ["phi", "theta", "psi"]] = np.nan
    meta = json.loads((dev / "dev_steady_wind_train.json").read_text())
    r = ac.reconstruct((frame, meta))
    opts = ac.reconstruction_options(meta["noise_std"])
    arrays = [frame[c].to_numpy(float) for c in (GYRO, ACCEL, ["phi", "theta", "psi"],
                                                  ["x_n", "y_e", "z_d"], ["vn", "ve", "vd"])]
    states, innovation = ref.reconstruct(0.02, *arrays, opts)
    core = r.states[[n for n in r.states.columns if n != "t" and not n.startswith("std_")]].to_numpy()
    assert core.shape == states.shape
    scale = np.maximum(np.abs(states).max(axis=0), 1e-3)
    np.testing.assert_allclose(core / scale, states / scale, atol=1e-7)
    np.testing.assert_allclose(r.innovations.drop(columns="t").to_numpy(), innovation, atol=1e-8)


def test_arrays_input_matches_record_input(dev):
    frame = pd.read_csv(dev / "dev_nominal_holdout.csv").head(1500)
    meta = json.loads((dev / "dev_nominal_holdout.json").read_text())
    from_record = ac.reconstruct((frame, meta))
    # Plain arrays: dt from t, sensor noises given by hand.
    arrays = {c: frame[c].to_numpy() for c in frame.columns}
    from_arrays = ac.reconstruct(arrays, noise_std=meta["noise_std"])
    np.testing.assert_allclose(from_arrays.states.to_numpy(), from_record.states.to_numpy(), rtol=1e-9, atol=1e-12)
    # Other noise choices give a different answer: the options are used.
    other = ac.reconstruct(arrays, {"air_velocity_noise": 2.0})
    assert abs(other.wind["std_n"] - from_record.wind["std_n"]) > 0.01
