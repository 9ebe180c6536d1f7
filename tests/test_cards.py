"""Maneuver cards: A and B against the development records' commanded strokes, segment kinds,
maneuvers, errors, and inputs_from_record."""
import numpy as np
import pandas as pd
import pytest

import re
from alexcore.records.cards import CardError, card_from_dict, card_names, inputs_from_record, limits, load_card
from alexcore.records.record import Record, RecordError, read_record

DEV = "flight-data/dev"
# The dev records write strokes with ~1e-8 m rounding; a card that reproduces the truth simulator's
# slew-limited steps and chirp lands far below this bound (measured: A 2e-16 m, B 1.1e-8 m).
RMS_TOL_M = 1e-6


def _record_rms(card, record):
    dl, dr = card.inputs(record.t)
    return (float(np.sqrt(np.mean((dl - record.channel("delta_l")) ** 2))),
            float(np.sqrt(np.mean((dr - record.channel("delta_r")) ** 2))))


@pytest.mark.parametrize("card_name, record", [("A", "dev_nominal_train"), ("B", "dev_nominal_holdout")])
def test_card_reproduces_dev_strokes(shared, card_name, record):
    rec = read_record(shared / DEV / record)
    card = load_card(card_name)
    rms_l, rms_r = _record_rms(card, rec)
    assert rms_l < RMS_TOL_M and rms_r < RMS_TOL_M, (rms_l, rms_r)
    assert card.duration_s == pytest.approx(rec.t[-1])
    assert card.maneuvers == rec.meta["maneuvers"]


@pytest.mark.parametrize("kind, card_name", [("train", "A"), ("holdout", "B")])
def test_every_dev_record_of_a_kind_flies_its_card(shared, kind, card_name):
    card = load_card(card_name)
    files = sorted((shared / DEV).glob(f"dev_*_{kind}.csv"))
    assert len(files) == len(re.findall(r"`dev_(\w+)_train`", (shared / DEV / "README.md").read_text())) >= 5
    for f in files:
        assert max(_record_rms(card, read_record(f))) < RMS_TOL_M, f.name


def test_a_and_b_differ():
    t = np.arange(0, 120.0, 0.02)
    a, b = load_card("A").inputs(t), load_card("B").inputs(t)
    assert np.sqrt(np.mean((a[0] - b[0]) ** 2)) > 0.05


def test_builtin_cards_load_and_stay_within_the_stroke():
    assert {"A", "B", "trim", "turns", "doublet", "symmetric", "standard"} <= set(card_names())
    for name in card_names():
        card = load_card(name)
        t = np.linspace(0.0, card.duration_s, 4001)
        dl, dr = card.inputs(t)
        assert dl.min() >= 0.0 and dr.min() >= 0.0
        assert max(dl.max(), dr.max()) <= limits()["stroke_max_m"]
        starts = [m["t_start"] for m in card.maneuvers]
        assert starts == sorted(starts) and card.maneuvers[-1]["t_end"] <= card.duration_s
        if name != "trim":
            assert max(dl.max(), dr.max()) > 0.05, name


def test_maneuvers_make_a_valid_record():
    card = load_card("A")
    t = np.arange(0, 6001) / 50.0
    dl, dr = card.inputs(t)
    rec = Record(pd.DataFrame({"t": t, "delta_l": dl, "delta_r": dr}),
                 {"format": "alex-flight-record/1", "rate_hz": 50.0, "maneuvers": card.maneuvers})
    assert [m.name for m in rec.maneuvers] == [s.name for s in card.segments]
    # The left turn's rows hold the left line pulled to 0.25 m (after the slew-limited ramp).
    seg = rec.data.iloc[rec.segment("left turn")]
    assert seg["delta_l"].max() == pytest.approx(0.25) and seg["delta_r"].abs().max() == 0.0


def test_slew_limit_bounds_every_step():
    card = load_card("A")
    step = card.step_s
    t = np.arange(0, int(card.duration_s / step) + 1) * step
    for d in card.inputs(t):
        assert np.abs(np.diff(d)).max() <= card.rate_limit_m_per_s * step * (1 + 1e-6)


def _card(*segments, duration=20.0, **head):
    return card_from_dict({"card": {"name": "x", "duration_s": duration, **head}, "segment": list(segments)})


def test_doublet_alternates_sides_with_unit_times():
    card = _card({"name": "d", "kind": "doublet", "t_start": 2.0, "t_end": 13.0, "amplitude_m": 0.1, "unit_s": 1.5,
                  "pattern": [3, 2, 1, 1], "first": "left"}, rate_limit_m_per_s=1e6)
    mid = 2.0 + np.array([2.25, 6.0, 8.25, 9.75, 10.8])       # middles of the four steps, and after
    dl, dr = card.inputs(mid)
    np.testing.assert_allclose(dl, [0.1, 0.0, 0.1, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(dr, [0.0, 0.1, 0.0, 0.1, 0.0], atol=1e-12)


def test_pulse_is_ramp_hold_ramp():
    card = _card({"name": "s", "kind": "pulse", "t_start": 1.0, "t_end": 10.0, "side": "right", "amplitude_m": 0.2,
                  "ramp_s": 1.0, "hold_s": 2.0})
    dl, dr = card.inputs([1.0, 1.5, 2.0, 3.9, 4.5, 5.0, 8.0])
    np.testing.assert_allclose(dr, [0.0, 0.1, 0.2, 0.2, 0.1, 0.0, 0.0], atol=2e-3)   # ramps 0.2 m/s < slew limit
    assert np.all(dl == 0.0)


def test_turn_ramp_and_symmetric():
    card = _card({"name": "t", "kind": "turn", "t_start": 0.0, "t_end": 6.0, "side": "left", "amplitude_m": 0.3,
                  "ramp_s": 2.0},
                 {"name": "b", "kind": "symmetric", "t_start": 8.0, "t_end": 12.0, "amplitude_m": 0.2})
    dl, dr = card.inputs([1.0, 3.0, 5.0, 10.0, 12.0 + 0.2 / 0.6 + 0.01])
    np.testing.assert_allclose(dl, [0.15, 0.3, 0.15, 0.2, 0.0], atol=2e-3)
    np.testing.assert_allclose(dr, [0.0, 0.0, 0.0, 0.2, 0.0], atol=2e-3)


def test_sweep_frequency_rises_linearly():
    card = _card({"name": "w", "kind": "sweep", "t_start": 0.0, "t_end": 20.0, "amplitude_m": 0.05,
                  "offset_m": 0.05, "f0_hz": 0.2, "f1_hz": 1.5})
    t = np.arange(0.5, 19.5, 0.001)
    dl, dr = card.inputs(t)
    np.testing.assert_allclose(dl + dr, 0.1, atol=1e-9)
    s = dr - dl
    crossings = t[np.flatnonzero(np.diff(np.sign(s)) != 0)]
    f_local = 0.5 / np.diff(crossings)                        # half periods
    f_expected = 0.2 + 1.3 * (0.5 * (crossings[1:] + crossings[:-1])) / 20.0
    np.testing.assert_allclose(f_local, f_expected, rtol=0.02)


def test_for_duration_cuts_and_extends():
    card = load_card("A")
    short = card.for_duration(35.0)
    assert short.maneuvers[-1] == {"name": "right turn", "t_start": 30.0, "t_end": 35.0}
    t = np.linspace(0, 35, 500)
    np.testing.assert_allclose(short.inputs(t), card.inputs(t), atol=1e-12)
    long = load_card("doublet").for_duration(40.0)
    assert long.maneuvers[-1] == {"name": "trim", "t_start": 30.0, "t_end": 40.0}
    assert np.all(np.array(long.inputs([31.0, 39.9])) == 0.0)
    with pytest.raises(CardError, match="duration"):
        card.for_duration(-1.0)


@pytest.mark.parametrize("segment, message", [
    ({"kind": "loop"}, "unknown kind 'loop'"),
    ({"kind": "turn", "side": "left", "amplitude_m": 0.2, "ramp": 1.0}, "unknown key .ramp. \\(did you mean .ramp_s.\\?\\)"),
    ({"kind": "turn", "side": "left"}, "needs 'amplitude_m'"),
    ({"kind": "turn", "side": "up", "amplitude_m": 0.2}, "'side' must be 'left' or 'right'"),
    ({"kind": "turn", "side": "left", "amplitude_m": 0.8}, "beyond the full stroke"),
    ({"kind": "turn", "side": "left", "amplitude_m": -0.1}, "non-negative number"),
    ({"kind": "doublet", "amplitude_m": 0.1, "unit_s": 2.0}, "needs 14 s"),
    ({"kind": "doublet", "amplitude_m": 0.1, "unit_s": 0.5, "pattern": [3, 0]}, "positive integers"),
    ({"kind": "sweep", "amplitude_m": 0.1, "offset_m": 0.05, "f0_hz": 0.2, "f1_hz": 1.0}, "below 0"),
])
def test_bad_segments_are_named(segment, message):
    seg = {"name": "bad one", "t_start": 1.0, "t_end": 5.0, **segment}
    with pytest.raises(CardError, match=message) as e:
        _card(seg)
    assert "segment[0] 'bad one'" in str(e.value)


def test_card_level_errors(tmp_path):
    a = {"name": "a", "kind": "trim", "t_start": 0.0, "t_end": 5.0}
    with pytest.raises(CardError, match="before segment\\[0\\] 'a' ends"):
        _card(a, {"name": "b", "kind": "trim", "t_start": 4.0, "t_end": 6.0})
    with pytest.raises(CardError, match="outside the card"):
        _card(a, duration=4.0)
    with pytest.raises(CardError, match="t_end .* is not after"):
        _card({"name": "c", "kind": "trim", "t_start": 3.0, "t_end": 3.0})
    with pytest.raises(CardError, match="unknown card 'Z'"):
        load_card("Z")
    bad = tmp_path / "bad.toml"
    bad.write_text("[card\nname=")
    with pytest.raises(CardError, match="not valid TOML"):
        load_card(bad)
    good = tmp_path / "mine.toml"
    good.write_text('[card]\nduration_s = 5.0\n[[segment]]\nname = "s"\nkind = "symmetric"\n'
                    't_start = 1.0\nt_end = 3.0\namplitude_m = 0.1\n')
    card = load_card(good)
    assert card.name == "mine" and card.inputs(2.0)[0] == pytest.approx(0.1)


def test_inputs_from_record(shared, tmp_path):
    rec = read_record(shared / DEV / "dev_nominal_holdout")
    t, dl, dr = inputs_from_record(rec)
    np.testing.assert_array_equal(t, rec.t)
    np.testing.assert_array_equal(dl, rec.data["delta_l"].to_numpy())
    np.testing.assert_array_equal(dr, rec.data["delta_r"].to_numpy())
    holed = rec.data.copy()
    holed.loc[7, "delta_r"] = np.nan
    with pytest.raises(RecordError, match="delta_r.*missing stroke"):
        inputs_from_record(Record(holed, rec.meta))


def test_slew_limiter_is_the_plain_recursion(rng):
    """The fast limiter (ramps stepped, tracking copied) against u_k = u_(k-1) + clip(target_k - u_(k-1))."""
    from alexcore.records.cards import _slew_limited
    steps = rng.uniform(0, 0.3, 40).repeat(rng.integers(1, 400, 40))       # plateaus of random length
    smooth = 0.1 + 0.05 * np.sin(np.linspace(0, 30, steps.size))            # tracked where it moves slowly
    target = np.vstack([steps, np.where(np.arange(steps.size) % 900 < 450, smooth, steps[::-1])])
    max_step = 6e-4
    expected = np.empty_like(target)
    for row, line in enumerate(target):
        u = 0.0
        for k, goal in enumerate(line):
            u += min(max(goal - u, -max_step), max_step)
            expected[row, k] = u
    np.testing.assert_allclose(_slew_limited(target, max_step), expected, rtol=0, atol=1e-15)
