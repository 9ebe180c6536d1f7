"""The model-structure check: on a record flown with a control-line pretension that the model
does not have, freeing F0_ctrl is significant, recovers the pretension, and moves the lateral
estimates back; a parameter that carries no misfit is not significant, alone or after F0_ctrl
has joined the fit (stepwise)."""
import json
import sys
from pathlib import Path

import pytest

from alexcore.config import settings
from alexcore.fitting.structure_check import check_structure
from alexcore.records.synthetic import simulate_record


def test_the_parameter_that_differs_absorbs_the_misfit(tmp_path):
    record, truth = simulate_record("A", seed=3, params={"F0_ctrl": 12.0}, progress=None)
    check = check_structure([record], candidates=["F0_ctrl", "damp_canopy_hinge"], progress=False)
    by_name = {c["name"]: c for c in check.candidates}
    f0, other = by_name["F0_ctrl"], by_name["damp_canopy_hinge"]
    assert check.candidates[0]["name"] == "F0_ctrl"
    threshold = settings("fitting")["structure_check"]["likelihood_ratio_threshold"]
    assert f0["significant"] and f0["likelihood_ratio"] > 10 * threshold
    assert abs(f0["value"] - 12.0) < 3 * f0["std"], f0
    assert f0["nominal"] == 15.0
    assert not other["significant"], other
    # With F0 freed the lateral estimates lie nearer the truth than without.
    lateral = list(check.base.parameters)
    base_error = sum(((check.base.result.parameters[n].value - truth["parameters"][n])
                      / check.base.result.parameters[n].std) ** 2 for n in lateral)
    freed_error = sum(((f0["fitted"][n] - truth["parameters"][n]) / check.base.result.parameters[n].std) ** 2
                      for n in lateral)
    assert freed_error < 0.5 * base_error
    # Stepwise: F0_ctrl joins, then the other candidate is freed beside it and is not significant.
    assert check.selected == ["F0_ctrl"] and len(check.steps) == 2
    assert check.steps[1][0]["name"] == "damp_canopy_hinge" and not check.steps[1][0]["significant"]
    assert "F0_ctrl" in check.final.parameters
    assert "F0_ctrl" in str(check) and json.loads(json.dumps(check.to_json()))["selected"] == ["F0_ctrl"]


def test_settings_name_known_parameters():
    from alexcore.mechanics.flight import Flight
    known = set(Flight.build().parameters)
    cfg = settings("fitting")["structure_check"]
    assert set(cfg["candidates"]) <= known
    assert set(cfg["nonnegative"]) <= set(cfg["candidates"])
    assert cfg["max_steps"] >= 1 and cfg["likelihood_ratio_threshold"] > 0


def test_independent_nominal_record_is_recovered_once_the_structure_parameters_are_freed(shared):
    """The guard of docs/estimation.md: on the independent nominal record, the 13 lateral
    estimates lie 3-17 std from its truth when fitted alone; with the three parameters that the
    structure check selects there (F0_ctrl, stiff_riser_x, CdS_load) freed beside them, every one
    lies within 3 std."""
    from alexcore.fitting.flight_fit import fit_records
    base = shared / "flight-data" / "dev" / "dev_nominal_train"
    truth = json.loads(base.with_suffix(".truth.json").read_text())
    lateral = truth["derived"]["lateral_parameters"]
    fit = fit_records([base], params=lateral + ["F0_ctrl", "stiff_riser_x", "CdS_load"], progress=False)
    z = {n: (fit.result.parameters[n].value - truth["parameters"][n]) / fit.result.parameters[n].std for n in lateral}
    assert all(abs(v) < 3.0 for v in z.values()), z


@pytest.mark.parametrize("pair, within, worst", [("relative_motion_drag", 13, 3.0), ("camera_misalignment", 11, 4.0)])
def test_a_dev_pair_with_its_effect_added_is_recovered(shared, pair, within, worst):
    """The guard of docs/estimation.md's table of the dev pairs once their effect is in the model
    (bench/bench_effect_fits.py, 13/13 within 3 std, max 1.5, and 11/13, max 3.2): the effect fitted
    as the diagnosis fits it, then the 13 lateral parameters and the three structure parameters with
    the effect at those values."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
    from bench_effect_fits import PAIRS, fit_pair
    r = fit_pair(pair, PAIRS[pair], ["F0_ctrl", "stiff_riser_x", "CdS_load"], shared / "flight-data" / "dev")
    assert r["within_3"] >= within and r["max_abs_z"] < worst, r["lateral_z"]
