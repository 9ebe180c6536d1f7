"""End to end: `alexcore simulate` (card and --inputs) and `alexcore study` with the flying ALEX
(alexcore.mechanics.flight) and the sensor model (alexcore.records.sensors). Flights are kept short."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from alexcore.mechanics import studies
from alexcore.records.cards import load_card
from alexcore.cli import main
from alexcore.config import settings
from alexcore.records.synthetic import initial_heading, simulate_record
from alexcore.records.record import Record, read_record, write_record

SENSOR_CHANNELS = ["p", "q", "r", "ax", "ay", "az", "phi", "theta", "psi", "x_n", "y_e", "z_d", "vn", "ve", "vd",
                   "xm", "ym", "psi_rel"] + [f"{a}{k}" for k in range(1, 5) for a in "uv"]


def test_simulate_card_writes_a_valid_record_triple(tmp_path, capsys):
    out = tmp_path / "sim_std"
    rc = main(["simulate", "--card", "standard", "--duration", "8", "--seed", "3",
               "--effects", "actuator_lag:tau_s=0.3,delay_s=0.1", "--effects", "imu_bias", "--out", str(out)])
    assert rc == 0
    assert "simulate:" in capsys.readouterr().err            # progress on stderr
    rec = read_record(out)                                   # validated on reading
    assert {"t", "delta_l", "delta_r", *SENSOR_CHANNELS} <= set(rec.data.columns)
    assert rec.rate_hz == 50.0 and rec.t[-1] == pytest.approx(8.0) and len(rec.data) == 401
    card = load_card("standard").for_duration(8.0)
    assert rec.meta["maneuvers"] == card.maneuvers
    dl, dr = card.inputs(rec.t)
    np.testing.assert_allclose(rec.channel("delta_l"), dl, atol=1e-12)
    np.testing.assert_allclose(rec.channel("delta_r"), dr, atol=1e-12)
    assert np.isnan(rec.channel("xm")[1::2]).all()           # video channels at 25 Hz
    assert np.isfinite(rec.channel("p")).all()
    assert rec.channel("z_d")[0] == pytest.approx(150.0, abs=5.0)   # 150 m below the drop point (GPS noise 1 m)
    # the right-line pulse turns the capsule right: heading grows
    psi = np.unwrap(rec.channel("psi"))
    assert psi[-1] - psi[0] > math.radians(5.0)
    truth = json.loads((tmp_path / "sim_std.truth.json").read_text())
    assert [(e["name"], e["side"]) for e in truth["effects"]] == [("actuator_lag", "process"), ("imu_bias", "measurement")]
    assert truth["effects"][0]["params"] == {"tau_s": 0.3, "delay_s": 0.1}
    assert truth["effects"][1]["params"]["gyro_z"] == 0.012
    assert truth["seed"] == 3 and truth["card"] == "standard"
    assert truth["parameters"]["Cnda"] == pytest.approx(0.07)
    assert truth["derived"]["lateral_parameters"][0] == "CYb"


def test_seed_and_effects_change_the_record():
    a, _ = simulate_record("doublet", duration=6.0, seed=1, progress=None)
    b, _ = simulate_record("doublet", duration=6.0, seed=2, progress=None)
    c, truth = simulate_record("doublet", duration=6.0, seed=1, effects=["imu_bias"], progress=None)
    assert not np.allclose(a.channel("p"), b.channel("p"))   # other sensor noise
    np.testing.assert_allclose(a.channel("delta_l"), b.channel("delta_l"))
    bias = np.nanmean(c.channel("r") - a.channel("r"))        # same seed: the difference is the bias
    assert bias == pytest.approx(truth["effects"][0]["params"]["gyro_z"], abs=3e-3)


def _short_record(shared, tmp_path, seconds=10.0):
    """The first seconds of dev_nominal_train, written as a record of its own."""
    rec = read_record(shared / "flight-data" / "dev" / "dev_nominal_train")
    keep = rec.t <= seconds + 1e-9
    meta = dict(rec.meta)
    meta["maneuvers"] = [{**m, "t_end": min(m["t_end"], seconds)} for m in rec.meta["maneuvers"] if m["t_start"] < seconds]
    meta["flight"] = "short"
    data = rec.data[keep].copy()
    data.loc[data["t"] >= 4.0, "delta_r"] = np.minimum(0.2, (data["t"] - 4.0) * 0.4)   # a turn to fly
    short = Record(data, meta)
    write_record(short, tmp_path / "short")
    return read_record(tmp_path / "short")


def test_simulate_inputs_flies_the_records_strokes(shared, tmp_path):
    src = _short_record(shared, tmp_path)
    rc = main(["simulate", "--inputs", str(tmp_path / "short"), "--seed", "5", "--out", str(tmp_path / "flown")])
    assert rc == 0
    sim = read_record(tmp_path / "flown")
    np.testing.assert_allclose(sim.t, src.t)
    np.testing.assert_allclose(sim.channel("delta_l"), src.channel("delta_l"))
    np.testing.assert_allclose(sim.channel("delta_r"), src.channel("delta_r"))
    assert sim.meta["camera"] == src.meta["camera"]
    assert sim.meta["markers_canopy_m"] == src.meta["markers_canopy_m"]
    assert sim.meta["maneuvers"] == src.meta["maneuvers"]
    truth = json.loads((tmp_path / "flown.truth.json").read_text())
    heading = initial_heading(src)
    assert truth["derived"]["heading0_rad"] == pytest.approx(heading)
    assert truth["derived"]["duration_s"] == pytest.approx(10.0)
    assert truth["card"] is None and truth["inputs_from"].endswith("short.csv")
    # it starts at the record's heading (AHRS noise 0.01 rad)
    d = np.angle(np.exp(1j * (np.nanmean(sim.channel("psi")[:25]) - heading)))
    assert abs(d) < 0.05
    # and the right line pulled turns it right
    psi = np.unwrap(sim.channel("psi"))
    assert psi[-1] - psi[200] > math.radians(3.0)


def test_inputs_with_duration_cuts(shared, tmp_path):
    src = _short_record(shared, tmp_path)
    rec, truth = simulate_record(src, duration=5.0, progress=None)
    assert rec.t[-1] == pytest.approx(5.0)
    assert all(m["t_end"] <= 5.0 for m in rec.meta["maneuvers"])
    np.testing.assert_allclose(rec.channel("delta_r"), src.channel("delta_r")[:251])


def test_simulate_refuses_bad_effects(tmp_path, capsys):
    rc = main(["simulate", "--card", "trim", "--effects", "wind:speed=3", "--out", str(tmp_path / "x")])
    assert rc == 2
    assert "unknown effect 'wind'" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())                      # nothing written


@pytest.fixture
def small_study(tmp_path, monkeypatch):
    """The studies on the standard input with two switches and two doubled parameters."""
    monkeypatch.setitem(settings("studies")["switches"], "names", ["sw_control_line", "sw_yaw_moment"])
    monkeypatch.setattr(studies, "doubling_names", lambda parameters, lateral: ["Cnda", "Cnr"])
    return tmp_path / "study"


def test_study_writes_plots_and_tables(small_study, capsys):
    rc = main(["study", "all", "--out", str(small_study)])
    assert rc == 0
    captured = capsys.readouterr()
    assert "[1/" in captured.err                             # progress per flight
    for name in ("switches", "doubling", "rigid"):
        assert (small_study / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
        table = pd.read_csv(small_study / f"{name}.csv")
        assert (small_study / f"{name}.md").read_text().splitlines()[0] == "| " + " | ".join(table.columns) + " |"
        assert f"## {name}" in captured.out
    sw = pd.read_csv(small_study / "switches.csv").set_index("switch")
    assert list(sw.index) == ["(nominal)", "sw_control_line", "sw_yaw_moment"]
    # the control line is the main driver of relative yaw (sheet, section 3)
    assert sw.loc["sw_control_line", "share"] > sw.loc["sw_yaw_moment", "share"]
    assert sw.loc["sw_control_line", "share"] > 0.2
    dbl = pd.read_csv(small_study / "doubling.csv")
    assert set(dbl["parameter"]) == {"Cnda", "Cnr"} and list(dbl["rank"]) == [1, 2]
    assert (dbl["score"] > 0).all() and dbl["score"].is_monotonic_decreasing
    rigid = pd.read_csv(small_study / "rigid.csv").set_index("model")
    assert rigid.loc["rigid", "rms_psi_rel_deg"] < 0.1 * rigid.loc["flexible", "rms_psi_rel_deg"]
    assert rigid.loc["rigid", "heading_change_deg"] > 5.0 and rigid.loc["flexible", "heading_change_deg"] > 5.0


def test_study_flights_match_in_and_out_of_process():
    """The parallel workers fly exactly what a serial run flies."""
    jobs = [studies._job(studies.NOMINAL), studies._job("2x Cnda", {"Cnda": 0.14})]
    serial = studies.run_flights(jobs, workers=1)
    parallel = studies.run_flights(jobs, workers=2)
    for label in ("nominal", "2x Cnda"):
        assert serial[label].error is None
        np.testing.assert_allclose(parallel[label].channels["psi_rel"], serial[label].channels["psi_rel"], atol=1e-9)
    assert not np.allclose(serial["nominal"].channels["psi_rel"], serial["2x Cnda"].channels["psi_rel"])
