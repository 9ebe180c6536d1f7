"""Experiment design: the information of a card agrees with the Cramer-Rao bounds of a fit of
its record; the designed card respects the duration and stroke limits, round-trips as a card
file, and carries more information than the reference card cut to the same length."""
import numpy as np
import pytest

from alexcore.config import settings
from alexcore.fitting import design
from alexcore.fitting.flight_fit import fit_records
from alexcore.records.cards import limits, load_card
from alexcore.records.synthetic import simulate_record


def test_card_information_predicts_the_fits_cramer_rao_std():
    card = load_card("A").for_duration(60.0)
    predicted = design.card_information(card, ["Cnda", "Cnr", "Clp"])
    record, truth = simulate_record(card, seed=1, progress=None)
    fit = fit_records([record], params=["Cnda", "Cnr", "Clp"], noise="record", progress=False)
    for name, rel in predicted.relative_std().items():
        e = fit.result.parameters[name]
        ratio = rel * abs(truth["parameters"][name]) / e.cramer_rao_std
        assert 0.8 < ratio < 1.25, (name, ratio)


def test_design_command_writes_a_card_richer_than_the_reference(tmp_path, capsys):
    from alexcore.cli import main
    out = tmp_path / "designed.toml"
    assert main(["design", "--params", "Cnda,Cnr,Clp,Clb", "--duration", "20", "--out", str(out)]) == 0
    assert "largest relative std" in capsys.readouterr().out
    assert out.with_suffix(".png").stat().st_size > 10_000
    card = load_card(out)
    assert card.duration_s == pytest.approx(20.0)
    t = np.linspace(0.0, 20.0, 2001)
    dl, dr = card.inputs(t)
    full = limits()["stroke_max_m"]
    assert np.all((0.0 <= dl) & (dl <= full)) and np.all((0.0 <= dr) & (dr <= full))
    assert max(np.ptp(dl), np.ptp(dr)) > 0.1                   # it does fly maneuvers
    params = ["Cnda", "Cnr", "Clp", "Clb"]
    ours = design.card_information(card, params)
    reference_card = load_card(settings("design")["design"]["reference_card"]).for_duration(20.0)
    reference = design.card_information(reference_card, params)
    assert ours.log_det() > reference.log_det() + 1.0
    assert max(ours.relative_std().values()) < max(reference.relative_std().values())


def test_too_short_a_card_is_refused():
    with pytest.raises(ValueError, match="no room"):
        design.design_card("lateral", duration=6.0, progress=False)


def test_card_files_keep_any_name():
    import tomllib
    for name in ['a"b', "c\\d", "e\x00f\n", "Kurvenflug ü"]:
        assert tomllib.loads("x = " + design._value(name))["x"] == name
