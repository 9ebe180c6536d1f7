"""The gap diagnosis on dev pairs (train -> hold-out). The truth files are read
here only to compare; the diagnosis must never open them. Candidates are
restricted to keep the suite's time: the verdict must pick the true effect
among process and measurement candidates and turbulence (filter error, which
must not claim the deterministic effects' misfit), and null on the nominal pair.
The candidate refits run in a local process pool, or on a Dask cluster with the same result."""
import builtins
import functools
import json
from pathlib import Path

import pytest

from alexcore import _core
from alexcore.diagnosis import diagnose
from conftest import SHARED

DEV = SHARED / "flight-data/dev"
CANDIDATES = ["actuator_lag", "camera_misalignment", "steady_wind", "turbulence"]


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


PAIRS = ["actuator_lag", "camera_misalignment", "steady_wind", "turbulence", "nominal"]
EXPECTED = {pair: (truth(pair)["effects"] or [{"name": None}])[0]["name"] for pair in PAIRS}   # before the guard is on
GUSTS = gust_intensities(truth("turbulence"))


@functools.cache
def diagnosed(pair):
    """The local-pool diagnosis of a dev pair, run once for the tests that read it."""
    return diagnose([DEV / f"dev_{pair}_train"], [DEV / f"dev_{pair}_holdout"], effects=CANDIDATES, progress=False)


@pytest.mark.parametrize("pair", PAIRS)
def test_verdict_names_the_true_effect(pair, no_truth):
    report = diagnosed(pair)
    expected = EXPECTED[pair]
    assert report["verdict"]["effect"] == expected
    for key in ("channels", "segments", "bands"):
        shares = [d["share"] for d in report["where"][key]]
        assert abs(sum(shares) - 1.0) < 1e-9 and shares == sorted(shares, reverse=True)
    cands = report["candidates"]
    assert {c["effect"] for c in cands} == set(CANDIDATES)
    for c in cands:
        assert c["holdout_cost"] is not None, (c["effect"], c.get("error"))
        assert abs(c["shrink"] - (1 - c["holdout_cost"] / report["baseline"]["holdout_cost"])) < 1e-12
    if expected:
        top = cands[0]
        assert top["effect"] == expected and top["significant"] and top["shrink"] > 0.5
        if expected == "steady_wind":   # 4 m/s from 270 deg: blowing east
            wind = top["params"]
            assert abs(wind["east_ms"]["value"] - 4.0) < 0.5 and abs(wind["north_ms"]["value"]) < 0.5
        if expected == "turbulence":    # light: 0.77 m/s in each component; measured 0.83, 0.89, 0.79
            for g, sigma in zip("uvw", GUSTS):
                assert 1 / 1.5 < top["params"][f"sigma_{g}_ms"]["value"] / sigma < 1.5
        turbulence = next(c for c in cands if c["effect"] == "turbulence")
        assert turbulence["significant"] == (expected == "turbulence")
    else:
        assert not any(c["significant"] for c in cands)
        assert report["baseline"]["holdout_cost"] < 1.5   # a well-modelled flight: the noise level


def test_dask_scheduler_gives_the_local_result(no_truth):
    from dask.distributed import LocalCluster
    pair = "actuator_lag"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        report = diagnose([DEV / f"dev_{pair}_train"], [DEV / f"dev_{pair}_holdout"], effects=CANDIDATES,
                          progress=False, scheduler=cluster.scheduler_address)
    local = diagnosed(pair)
    assert report["verdict"]["effect"] == local["verdict"]["effect"]
    costs = lambda r: {c["effect"]: c["holdout_cost"] for c in r["candidates"]}
    assert costs(report) == pytest.approx(costs(local), rel=1e-9)
