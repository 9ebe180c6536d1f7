"""The gap diagnosis on the independent dev pairs (train -> hold-out). The truth files are read
here only to compare; the diagnosis must never open them. Candidates are restricted to keep the
suite's time, but always hold process, measurement and turbulence candidates: the verdict must
name the true effects and nothing else, `unexplained` when the true effect is withheld, and null on
the nominal pair. Records as they come from a real flight (no video, no maneuver list, a mixed
set) and the command line are tested on the same pairs."""
import builtins
import functools
import json
import subprocess
import sys
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from alexcore import _core
from alexcore.diagnosis import CONFIG, diagnose
from alexcore.diagnosis import candidates as cd
from alexcore.diagnosis import statistics as st
from alexcore.diagnosis.channels import VIDEO_CHANNELS, ChannelWarning, judged_channels
from alexcore.diagnosis.stepwise import _baseline
from alexcore.fitting.flight_fit import _records
from alexcore.records.record import Record, RecordError, read_record, write_record
from conftest import SHARED

DEV = SHARED / "flight-data/dev"
CANDIDATES = ["actuator_lag", "camera_misalignment", "steady_wind", "line_elasticity", "imu_bias", "turbulence"]


@pytest.fixture
def no_truth(monkeypatch):
    real_open, real_read = builtins.open, Path.read_text

    def guarded_open(file, *a, **k):
        assert not str(file).endswith(".truth.json"), f"the diagnosis opened {file}"
        return real_open(file, *a, **k)

    def guarded_read(self, *a, **k):
        assert not str(self).endswith(".truth.json"), f"the diagnosis read {self}"
        return real_read(self, *a, **k)
    monkeypatch.setattr(builtins, "open", guarded_open)
    monkeypatch.setattr(Path, "read_text", guarded_read)


def truth(pair):
    return json.loads((DEV / f"dev_{pair}_holdout.truth.json").read_text())


def gust_intensities(truth):
    """The Dryden sigma_u, v, w [m/s] the truth simulator flew (its altitude: h0_agl less the drop height)."""
    w20 = truth["effects"][0]["params"]["w20_ms"]
    return _core.dryden_scales(w20, truth["parameters"]["h0_agl"] - truth["parameters"]["z0_drop"])["sigma"]


PAIRS = ["actuator_lag", "camera_misalignment", "steady_wind", "turbulence", "nominal", "two_effects"]
EXPECTED = {pair: sorted(e["name"] for e in truth(pair)["effects"]) for pair in PAIRS}   # before the guard is on
GUSTS = gust_intensities(truth("turbulence"))


def pair(name):
    return [DEV / f"dev_{name}_train"], [DEV / f"dev_{name}_holdout"]


@functools.cache
def diagnosed(name, effects=tuple(CANDIDATES)):
    """The local-pool diagnosis of a dev pair, run once for the tests that read it."""
    return diagnose(*pair(name), effects=list(effects), progress=False).report


@pytest.mark.parametrize("name", PAIRS)
def test_verdict_names_the_true_effects_and_nothing_else(name, no_truth):
    report = diagnosed(name)
    json.dumps(report)   # plain types only: diagnosis.json is written from it
    expected = EXPECTED[name]
    v = report["verdict"]
    assert sorted(e["effect"] for e in v["effects"]) == expected
    assert v["effect"] == (v["effects"][0]["effect"] if expected else None)
    for key in ("channels", "segments", "bands"):
        shares = [d["share"] for d in report["where"][key]]
        assert abs(sum(shares) - 1.0) < 1e-9 and shares == sorted(shares, reverse=True)
    cands = report["candidates"]
    assert {c["effect"] for c in cands} == set(CANDIDATES)
    for c in cands:
        if c.get("skipped"):   # turbulence on a residual that repeats with the inputs: not judged
            assert c["effect"] == "turbulence" and not c["significant"]
            assert c["input_driven_share"] > CONFIG["candidates"]["turbulence"]["max_input_driven"]
            continue
        assert c["holdout_cost"] is not None, (c["effect"], c.get("error"))
        if c["effect"] != "turbulence":   # a refit: converged within its iteration budget, or judged where it ended
            assert isinstance(c["converged"], bool)
        if c.get("stopped"):   # run far outside its range (line_elasticity on the nominal pair): never named
            assert not c["plausible"] and not c["converged"] and all(p["std"] is None for p in c["params"].values())
        assert abs(c["shrink"] - (1 - c["holdout_cost"] / report["baseline"]["holdout_cost"])) < 1e-12
    # The cumulative shrink is against the baseline, each step's against the step before.
    cost = report["baseline"]["holdout_cost"]
    for e, s in zip(v["effects"], report["steps"]):
        assert abs(e["step_shrink"] - (1 - s["gap"]["cost"] / cost)) < 1e-9
        cost = s["gap"]["cost"]
        assert abs(e["shrink"] - (1 - cost / report["baseline"]["holdout_cost"])) < 1e-9
    assert abs(v["shrink"] - (1 - v["remaining_cost"] / report["baseline"]["holdout_cost"])) < 1e-12
    if expected:
        assert v["shrink"] > 0.5
        # With turbulence the gust filter's innovations are not white, but no more coloured than in
        # the flights the model makes itself (remaining_gap's reference_ratios).
        assert not v["unexplained"], v["remaining_gap"]
        first = v["effects"][0]
        if first["effect"] == "steady_wind" and name == "steady_wind":   # 4 m/s from 270 deg: blowing east
            wind = first["params"]
            assert abs(wind["east_ms"]["value"] - 4.0) < 0.5 and abs(wind["north_ms"]["value"]) < 0.5
        if first["effect"] == "turbulence":    # light: 0.77 m/s in each component
            for g, sigma in zip("uvw", GUSTS):
                assert 1 / 1.5 < first["params"][f"sigma_{g}_ms"]["value"] / sigma < 1.5
    else:
        assert not v["unexplained"] and v["remaining_gap"]["ratio"] < 1.05
        assert report["baseline"]["holdout_cost"] < 1.5   # a well-modelled flight: the noise level


RIVALS = {"actuator_lag": ("control_line_friction",)}   # candidates beyond CANDIDATES for a withheld effect


@pytest.mark.parametrize("name", ["steady_wind", "actuator_lag", "relative_motion_drag"])
def test_a_withheld_effect_is_unexplained_not_another_name(name, no_truth):
    """relative_motion_drag is never a candidate here: its misfit, a function of the twist, must
    not be taken for gusts (the motion part of the input-driven share). With the lag withheld,
    control-line friction takes up part of its misfit and leaves the rest in the same channels:
    not named either (the claimed channels' remaining gap)."""
    report = diagnosed(name, tuple(c for c in CANDIDATES if c != name) + RIVALS.get(name, ()))
    v = report["verdict"]
    assert v["effects"] == [] and v["effect"] is None
    assert v["unexplained"] and v["remaining_gap"]["ratio_lower"] > 1.0
    shares = {c["name"]: c["share"] for c in v["where"]["channels"]}
    expected_channels = {"steady_wind": {"vn", "ve"}, "actuator_lag": {"psi_rel", "r", "ym", "p", "phi", "u1", "v1",
                                                                        "u2", "v2", "u3", "v3", "u4", "v4"},
                         "relative_motion_drag": {"q", "theta", "vn", "ve", "vd"}}[name]
    assert sum(shares[c] for c in expected_channels if c in shares) > 0.5


@pytest.mark.parametrize("path, stop", [
    ([1.0, 2.45, 3.18, 3.60, 3.83, 3.95, 4.02], 5),   # dev_actuator_lag's run outward: stopped past 3.75
    ([1.0, 1.6, 2.2, 2.6, 2.7, 2.72], None),          # settles slightly outside: its std may yet excuse it
    ([1.0, 2.0, 4.5, 3.0, 2.0, 1.6], None),           # far out for one step, then back in
    ([1.0, 4.5, 4.5, 4.0, 4.2, 4.4], 5),              # a new run's start (the same point), a turn, then out again
])
def test_a_refit_is_stopped_only_when_its_parameter_runs_far_out(path, stop):
    """apparent_mass.scale, plausible 0.5 to 1.5: implausible whatever its std beyond 2.25 widths
    outside (3.75); stopped only at the second accepted step in a row out there, each further out."""
    watch = cd.FarOut("apparent_mass", ["Cnda", "Cnr", "k_ctrl", "apparent_mass.scale"])
    stopped_at = None
    for k, scale in enumerate(path):
        try:
            watch(SimpleNamespace(iteration=k, step_accepted=True, theta=np.array([0.06, -0.24, 350.0, scale])))
        except cd.Stopped:
            stopped_at = k
            break
    assert stopped_at == stop
    if stop is not None:
        assert watch.theta[3] == path[stop] and "apparent_mass.scale" in watch.stopped


def test_a_refit_far_outside_the_plausible_range_is_stopped_and_says_so(no_truth):
    """On dev_actuator_lag the added mass soaks up part of the lag: its scale runs towards 4.07 in
    ten iterations of linear convergence. The refit ends past 3.75, judged at the values there, and
    its entry says so: not plausible, no std."""
    train, holdout = (_records(p) for p in pair("actuator_lag"))
    channels = judged_channels(train, holdout)
    model, _ = _baseline(train, holdout, channels, lambda m: None)
    out = cd.refit("apparent_mass", [], train, holdout, model.fitted, channels, None)
    entry, _ = cd.judge("apparent_mass", out, model, st.blocks(model.holdout, channels), channels)
    assert entry["stopped"] and not entry["plausible"] and entry["implausible"][0].startswith("refit stopped")
    assert entry["params"]["scale"]["std"] is None and 3.75 < entry["params"]["scale"]["value"] < 4.07
    assert out["iterations"] < 8 and out["fitted"]["apparent_mass.scale"] == entry["params"]["scale"]["value"]
    assert not entry["converged"]


def test_the_cause_in_another_model_form_stays_named_beside_an_unexplained_gap(no_truth):
    """The independent simulator's control-line friction is not alexcore's play model: friction
    removes nearly all of the misfit where it acts (vn) but not quite, and an actuator lag then
    takes up part of the rest. The lag leaves a gap in its channels having removed only part of
    their misfit: not named. Friction removed nearly all of its channels' misfit: named, with the
    remainder reported unexplained, not rejected with the lag."""
    report = diagnosed("control_line_friction", tuple(CANDIDATES) + ("control_line_friction",))
    v = report["verdict"]
    assert [e["effect"] for e in v["effects"]] == ["control_line_friction"]
    assert v["unexplained"] and v["shrink"] > 0.99
    first = report["steps"][0]
    assert first["effect"] == "control_line_friction" and "vn" in first["claimed_channels"]
    assert first["explained"] >= CONFIG["attribution"]["gap_explained"] and "rejected" not in first
    for later in report["steps"][1:]:   # the lag, soaking part of what friction's form misses
        assert later["rejected"]


@pytest.fixture(scope="module")
def lag_in_gusts(tmp_path_factory):
    """An alexcore-flown pair (cards A, B) with the library's actuator lag in strong turbulence
    (W20 = 15 m/s), and the lag it was flown with."""
    import alexcore as ac
    d = tmp_path_factory.mktemp("lag_in_gusts")
    spec = [{"name": "actuator_lag", "params": {}}, {"name": "turbulence", "params": {"w20_ms": 15.0}}]
    for card, seed, part in (("A", 1, "train"), ("B", 3, "holdout")):
        rec, flown = ac.simulate_record(card, effects=spec, seed=seed, name=part, progress=None)
        ac.write_simulation(rec, flown, d / part)
    return d / "train", d / "holdout", flown["effects"][0]["params"]


def test_a_deterministic_effect_in_strong_turbulence_is_named_through_the_gust_filter(lag_in_gusts):
    """The gusts drown the lag's improvement of the plain hold-out residuals (a few per cent, not
    significant), so turbulence is selected first; through its filter the lag then shrinks the
    innovations by more than half, and is named. Nothing else is."""
    train, holdout, lag = lag_in_gusts
    report = diagnose([train], [holdout], effects=CANDIDATES, progress=False).report
    json.dumps(report)
    first = {c["effect"]: c for c in report["candidates"]}
    assert not first["actuator_lag"]["significant"] and first["actuator_lag"]["shrink"] < 0.2
    v = report["verdict"]
    assert [e["effect"] for e in v["effects"]] == ["turbulence", "actuator_lag"]
    assert v["effects"][1]["step_shrink"] > 0.5
    fitted = v["effects"][1]["params"]   # the total lag is well determined; its split less so in gusts
    assert abs(fitted["tau_s"]["value"] + fitted["delay_s"]["value"] - lag["tau_s"] - lag["delay_s"]) < 0.15


def _stripped(src: Path, dest: Path, video=True, maneuvers=True, noise_drop=()) -> Path:
    """A copy of a dev record as a real flight may come: without the video (columns, camera,
    markers), without its maneuver list, or with channels missing from noise_std."""
    rec = read_record(src)
    data, meta = rec.data.copy(), json.loads(json.dumps(rec.meta))
    if not video:
        data = data.drop(columns=[c for c in VIDEO_CHANNELS if c in data.columns])
        for key in ("camera", "markers_canopy_m"):
            meta.pop(key, None)
        meta["noise_std"] = {k: v for k, v in meta["noise_std"].items() if k not in VIDEO_CHANNELS}
        meta["channel_rate_hz"] = {k: v for k, v in meta.get("channel_rate_hz", {}).items() if k not in VIDEO_CHANNELS}
    if not maneuvers:
        meta.pop("maneuvers", None)
    for c in noise_drop:
        meta["noise_std"].pop(c)
    write_record(Record(data, meta), dest)
    return dest


def test_a_gps_imu_record_without_maneuvers_is_diagnosable(tmp_path, no_truth):
    train, holdout = pair("steady_wind")
    t = _stripped(train[0], tmp_path / "train", video=False, maneuvers=False)
    h = _stripped(holdout[0], tmp_path / "holdout", video=False, maneuvers=False)
    report = diagnose([t], [h], effects=["camera_misalignment", "steady_wind", "imu_bias"], progress=False).report
    assert not set(report["channels"]) & set(VIDEO_CHANNELS)
    assert set(report["skipped_candidates"]) == {"camera_misalignment"}
    assert [e["effect"] for e in report["verdict"]["effects"]] == ["steady_wind"]
    assert report["noise_floor"]["blocks"].startswith("windows of")   # fixed blocks from the autocorrelation
    assert len(report["where"]["segments"]) >= 8


def test_a_mixed_set_is_judged_on_the_channels_it_shares(tmp_path):
    train, holdout = pair("nominal")
    h = _stripped(holdout[0], tmp_path / "holdout", video=False)
    report = diagnose(train, [h], effects=["camera_misalignment", "steady_wind"], progress=False).report
    assert set(report["channels"]) == {"p", "q", "r", "ax", "ay", "az", "phi", "theta", "vn", "ve", "vd"}
    assert report["verdict"]["effects"] == [] and not report["verdict"]["unexplained"]


def test_records_that_share_no_judged_channel_get_an_error_naming_both(tmp_path):
    train, holdout = pair("nominal")
    t = _stripped(train[0], tmp_path / "train", noise_drop=["p", "q", "r", "ax", "ay", "az", "phi", "theta"])
    h = _stripped(holdout[0], tmp_path / "holdout", video=False, noise_drop=["vn", "ve", "vd"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ChannelWarning)
        with pytest.raises(RecordError, match="share no channel") as e:
            diagnose([t], [h], effects=["steady_wind"], progress=False)
    assert "train" in str(e.value) and "holdout" in str(e.value)


def test_a_channel_without_noise_std_is_skipped_with_a_warning_or_an_error_when_asked_for(tmp_path):
    train, holdout = pair("nominal")
    t = read_record(_stripped(train[0], tmp_path / "train", noise_drop=["ay"]))
    h = read_record(holdout[0])
    with pytest.warns(ChannelWarning, match="'ay'"):
        channels = judged_channels([t], [h])
    assert "ay" not in channels and "ax" in channels
    with pytest.raises(RecordError, match="noise_std.*'ay'"):
        judged_channels([t], [h], ["p", "ay"])
    with pytest.raises(ValueError, match="unknown channel"):
        judged_channels([t], [h], ["p", "nope"])


def test_the_command_writes_the_report_and_the_json(tmp_path):
    train, holdout = pair("actuator_lag")
    out = tmp_path / "diag"
    run = subprocess.run([sys.executable, "-m", "alexcore.cli", "diagnose", "--train", str(train[0]),
                          "--holdout", str(holdout[0]), "--effects", "actuator_lag,steady_wind", "--workers", "2",
                          "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert "verdict: actuator_lag" in run.stdout
    report = json.loads((out / "diagnosis.json").read_text())
    assert [e["effect"] for e in report["verdict"]["effects"]] == ["actuator_lag"]
    page = (out / "report.html").read_text()
    assert "Step 1: actuator_lag" in page and page.count("data:image/png;base64,") >= 3
    assert "[diagnose] step 1" in run.stderr   # progress


def test_the_command_rejects_bad_options(tmp_path):
    train, holdout = pair("nominal")
    for extra, message in ((["--workers", "0"], "--workers"), (["--channels", "p,nope"], "unknown channel")):
        run = subprocess.run([sys.executable, "-m", "alexcore.cli", "diagnose", "--train", str(train[0]),
                              "--holdout", str(holdout[0]), "--out", str(tmp_path / "x"), *extra],
                             capture_output=True, text=True, timeout=300)
        assert run.returncode == 2 and message in run.stderr, run.stderr


def test_dask_scheduler_gives_the_local_result(no_truth):
    from dask.distributed import LocalCluster
    effects = ["actuator_lag", "steady_wind"]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        report = diagnose(*pair("actuator_lag"), effects=effects, progress=False,
                          scheduler=cluster.scheduler_address).report
    local = diagnose(*pair("actuator_lag"), effects=effects, progress=False).report
    assert report["verdict"]["effects"] == local["verdict"]["effects"]
    costs = lambda r: {c["effect"]: c["holdout_cost"] for c in r["candidates"]}
    assert costs(report) == pytest.approx(costs(local), rel=1e-9)


def test_the_gap_reference_is_the_same_on_dask_as_on_the_local_pool(no_truth):
    """With turbulence in the model its gap reference's replicate flights go to the workers, each
    from its own random stream: the ratios do not depend on the executor or on which worker
    finishes first."""
    from dask.distributed import LocalCluster
    kw = dict(effects=["turbulence", "steady_wind"], progress=False, max_steps=1)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        report = diagnose(*pair("turbulence"), scheduler=cluster.scheduler_address, **kw).report
    local = diagnose(*pair("turbulence"), **kw).report
    assert [e["effect"] for e in local["verdict"]["effects"]] == ["turbulence"]
    ratios = local["verdict"]["remaining_gap"]["reference_ratios"]
    assert len(ratios) == CONFIG["unexplained"]["gap_replicates"] and len(set(ratios)) == len(ratios)
    assert report["verdict"]["remaining_gap"]["reference_ratios"] == ratios


def test_a_record_given_as_its_own_holdout_is_refused():
    train, _ = pair("nominal")
    with pytest.raises(RecordError, match="given once"):
        diagnose(train, train, effects=["steady_wind"], progress=False)
