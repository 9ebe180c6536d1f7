"""Output-error fits of flight records: recovery on records simulated by
alexcore with known parameters, hold-out validation, bad input."""
import json

import numpy as np
import pytest

import alexcore as ac
from alexcore.fitting.flight_fit import fit_records


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """A card-A flight simulated by alexcore with Cnda and Cnr off their nominal values."""
    out = tmp_path_factory.mktemp("sim")
    truth = {"Cnda": 0.085, "Cnr": -0.30}
    rec, _ = ac.simulate_record("A", duration=60.0, seed=3, params=truth, progress=None)
    ac.write_record(rec, out / "train")
    rec, _ = ac.simulate_record("B", duration=30.0, seed=4, params=truth, progress=None)
    ac.write_record(rec, out / "holdout")
    return out / "train", truth


def test_fit_recovers_known_parameters_within_3_sigma(simulated):
    stem, truth = simulated
    fit = fit_records([stem], params=["Cnda", "Cnr"], progress=False)
    for name, value in truth.items():
        e = fit.result.parameters[name]
        assert abs(e.value - value) < 3 * e.std + 1e-9, (name, e.value, e.std)
        assert e.std > 0 and np.isfinite(e.std)
    assert fit.result.cost < fit.result.cost_initial
    assert set(fit.to_json()["channels"]) == set(fit.channels)


def test_fit_command_writes_fit_json_with_holdout(simulated, tmp_path):
    from alexcore.cli import main
    stem, _ = simulated
    holdout = stem.with_name("holdout")
    assert main(["fit", str(stem), "--params", "Cnda", "--holdout", str(holdout), "--out", str(tmp_path)]) == 0
    js = json.loads((tmp_path / "fit.json").read_text())
    assert set(js["parameters"]["Cnda"]) >= {"value", "std"}
    assert "cost" in js and "holdout" in js and "psi_rel" in js["holdout"]["channels"]
    assert (tmp_path / "fit.png").stat().st_size > 10_000


def test_fit_command_structure_check_frees_the_parameter_that_differs(simulated, tmp_path, capsys):
    """Only Cnda fitted on a record flown with Cnr off its nominal value: the check frees Cnr
    (significant) and not CDds, and fit.json is the fit with Cnr freed."""
    from alexcore.cli import main
    stem, truth = simulated
    assert main(["fit", str(stem), "--params", "Cnda", "--structure-check", "--candidates", "Cnr,CDds",
                 "--out", str(tmp_path / "s")]) == 0
    js = json.loads((tmp_path / "s" / "structure.json").read_text())
    assert js["selected"] == ["Cnr"] and [c["name"] for c in js["steps"][0]] == ["Cnr", "CDds"]
    assert not js["steps"][1][0]["significant"]
    fit = json.loads((tmp_path / "s" / "fit.json").read_text())["parameters"]
    assert set(fit) == {"Cnda", "Cnr"} and abs(fit["Cnr"]["value"] - truth["Cnr"]) < 3 * fit["Cnr"]["std"]
    assert (tmp_path / "s" / "structure.png").stat().st_size > 5_000
    assert main(["fit", str(stem), "--params", "Cnda", "--structure-check", "--candidates", "Cn_nope",
                 "--out", str(tmp_path / "t")]) == 2
    assert "'Cn_nope'" in capsys.readouterr().err and not (tmp_path / "t" / "structure.json").exists()


def _diagnosis(path, effects):
    """A diagnosis.json whose verdict named these effects ({effect: {param: value}})."""
    path.write_text(json.dumps({"verdict": {"effects": [
        {"effect": e, "params": {k: {"value": v, "std": 0.01} for k, v in p.items()}} for e, p in effects.items()]}}))
    return path


def test_fit_carries_the_effects_a_diagnosis_named(shared, tmp_path, capsys):
    """--effects-from: the verdict's deterministic effects at their fitted values are in the model
    (the wind of the steady-wind pair lowers the cost by far), turbulence is skipped and said so,
    fit.json lists them; a malformed or unknown report is refused naming the file."""
    from alexcore.cli import main
    stem = shared / "flight-data" / "dev" / "dev_steady_wind_train"
    diag = _diagnosis(tmp_path / "diagnosis.json", {"turbulence": {"sigma_u_ms": 1.0},
                                                    "steady_wind": {"north_ms": 0.0, "east_ms": 4.0}})
    fit = ["fit", str(stem), "--params", "Cnr", "--channels", "r,phi,vn,ve"]   # a steady wind shows in vn, ve
    assert main([*fit, "--effects-from", str(tmp_path), "--out", str(tmp_path / "w")]) == 0
    assert "not carried: turbulence" in capsys.readouterr().err
    assert main([*fit, "--out", str(tmp_path / "n")]) == 0
    with_wind, without = (json.loads((tmp_path / d / "fit.json").read_text()) for d in ("w", "n"))
    assert with_wind["effects"] == [{"name": "steady_wind", "side": "process",
                                     "values": {"speed_ms": 0.0, "from_deg": 270.0, "north_ms": 0.0, "east_ms": 4.0}}]
    assert without["effects"] == []
    assert with_wind["cost"] < without["cost"] - 1000
    (tmp_path / "bad.json").write_text('{"verdict": {"effects": [{"effect": "steady_wind"}]}}')
    _diagnosis(tmp_path / "other.json", {"gremlins": {"x": 1.0}})
    for name, message in (("bad.json", "not a diagnosis.json"), ("other.json", "'gremlins', not a candidate"),
                          ("missing.json", "cannot read the diagnosis")):
        assert main(["fit", str(stem), "--effects-from", str(tmp_path / name), "--out", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err
        assert name in err and message in err, err
    assert not (tmp_path / "x" / "fit.json").exists()


def test_fit_errors_name_the_problem(simulated, tmp_path):
    stem, _ = simulated
    with pytest.raises(ValueError, match="unknown parameter 'Cn_nope'"):
        fit_records([stem], params=["Cn_nope"], progress=False)
    with pytest.raises(ValueError, match="exclude its start value"):
        fit_records([stem], params=["Cnda"], bounds={"Cnda": (0.1, 0.2)}, progress=False)
    rec = ac.read_record(stem)
    rec.data["psi_rel"] = np.nan
    ac.write_record(rec, tmp_path / "blind")
    with pytest.raises(ac.RecordError, match="psi_rel"):
        fit_records([tmp_path / "blind"], params=["Cnda"], progress=False)


def test_fit_jacobian_from_idas_sensitivities_matches_differences(simulated, monkeypatch):
    """The fit's Jacobian from IDAS sensitivities (system parameters, with
    the trim's dependence) and sensor-model differences (an IMU bias) against
    central differences of tightly integrated runs, noise-weighted."""
    from alexcore.fitting import flight_fit as fitting
    from alexcore.config import settings
    stem, _ = simulated
    rec = ac.read_record(stem)
    fl = fitting.Flight.build()
    names, channels = ["Cnda", "Cnr", "imu_bias.gyro_z"], list(settings("fitting")["channels"])
    theta = np.array([fl.parameters["Cnda"] * 1.1, fl.parameters["Cnr"] * 0.9, 0.002])
    sim = fitting.record_simulator(fl, rec, names, channels, jacobian="sensitivities")
    Y, dY = sim.sensitivities(theta)
    assert fitting.record_simulator(fl, rec, names, channels, jacobian="differences").sensitivities(theta) is None
    monkeypatch.setitem(settings("fitting"), "rtol", 1e-9)
    ref = fitting.record_simulator(fl, rec, names, channels, jacobian="differences")
    sigma = np.array([rec.noise_std[c] for c in channels])
    assert np.nanmax(np.abs(Y - ref.simulate(theta)) / sigma) < 0.05   # the same outputs, to the integrator's error
    for k, name in enumerate(names):
        h = 1e-3 * max(abs(theta[k]), 1e-3)
        tp, tm = theta.copy(), theta.copy()
        tp[k] += h
        tm[k] -= h
        fd = (ref.simulate(tp) - ref.simulate(tm)) / (2 * h)
        err = np.sqrt(np.nanmean(((dY[k] - fd) / sigma) ** 2)) / np.sqrt(np.nanmean((fd / sigma) ** 2))
        assert err < 0.05, (name, err)
    with pytest.raises(ValueError, match="jacobian"):
        fitting.record_simulator(fl, rec, names, channels, jacobian="adjoint")


def test_sensitivity_of_a_parameter_near_zero_holds_whatever_the_start(simulated, monkeypatch):
    """A fitted parameter that passes near 0 (Clda at -2e-5, nominal -0.0035) keeps an accurate
    sensitivity, the same from simulators built at different start values: its steps are scaled
    by the start, not by theta (|theta| would drown them in round-off, and the bound of the weak
    Clr/Clda direction would depend on the start: docs/estimation.md, "Sensitivity scales")."""
    from alexcore.fitting import flight_fit as fitting
    from alexcore.config import settings
    stem, _ = simulated
    rec = ac.read_record(stem)
    names, channels = ["Clr", "Clda"], list(settings("fitting")["channels"])
    nominal = fitting.Flight.build()
    theta = np.array([nominal.parameters["Clr"] * 1.1, -2e-5])
    sigma = np.array([rec.noise_std[c] for c in channels])
    dY = [fitting.record_simulator(fitting.Flight.build(params={n: nominal.parameters[n] * f for n in names}),
                                   rec, names, channels, jacobian="sensitivities").sensitivities(theta)[1]
          for f in (1.0, 1.2)]
    monkeypatch.setitem(settings("fitting"), "rtol", 1e-9)
    ref = fitting.record_simulator(nominal, rec, names, channels, jacobian="differences")
    h = 1e-2 * abs(nominal.parameters["Clda"])  # the retrims' own noise (1e-8) swamps smaller steps
    fd = (ref.simulate(theta + [0.0, h]) - ref.simulate(theta - [0.0, h])) / (2 * h)
    size = np.sqrt(np.nanmean((fd / sigma) ** 2))
    for d in dY:
        assert np.sqrt(np.nanmean(((d[1] - fd) / sigma) ** 2)) / size < 0.02
    assert np.sqrt(np.nanmean(((dY[0][1] - dY[1][1]) / sigma) ** 2)) / size < 0.01


def test_fit_figure_labels_carry_each_channels_unit():
    """fit.png's panels: angles in deg, rates in deg/s, the rest in their SI unit (data/records.toml [display])."""
    from alexcore.reports.fit import _display
    deg = np.degrees(1.0)
    assert _display("phi") == ("phi [deg]", deg) and _display("psi_rel") == ("psi_rel [deg]", deg)
    assert _display("p") == ("p [deg/s]", deg) and _display("r") == ("r [deg/s]", deg)
    assert _display("ay") == ("ay [m/s²]", 1.0) and _display("ym") == ("ym [m]", 1.0)
    assert _display("not_a_channel") == ("not_a_channel", 1.0)


def test_fitted_camera_angles_are_the_true_camera_also_at_zero():
    """With the camera angles fitted, theta sets the true camera everywhere: the outputs are
    continuous through theta = 0. The model used to keep the effect's default misalignment at
    exactly zero and the calibrated camera just beside it, so a fit from zero saw a jump and
    could not move, and the diagnosis found a misalignment only when it equalled the default."""
    from conftest import SHARED
    from alexcore.mechanics.effects import Effect
    from alexcore.fitting.flight_fit import record_simulator
    from alexcore.mechanics.flight import Flight
    from alexcore.records.record import read_record
    rec = read_record(SHARED / "flight-data/dev/dev_camera_misalignment_train")
    angles = ["camera_misalignment.droll_deg", "camera_misalignment.dpitch_deg", "camera_misalignment.dyaw_deg"]
    sim = record_simulator(Flight.build(), rec, angles, ["u1", "v1", "u2", "v2"], [Effect("camera_misalignment")])
    at_zero, beside = sim.simulate(np.zeros(3)), sim.simulate(np.array([1e-9, 0.0, 0.0]))
    assert np.nanmax(np.abs(at_zero - beside)) < 1e-4   # pixels; the jump was the default's 2, -3, 2 deg
    tilted = sim.simulate(np.array([2.0, -3.0, 2.0]))
    assert np.nanmax(np.abs(tilted - at_zero)) > 5.0
