"""The diagnosis' statistics on residuals whose make-up is known: white noise of a misstated size,
a slow misfit, gusts-like coloured noise, a deterministic response to the inputs."""
import numpy as np
import pandas as pd
import pytest

from alexcore.diagnosis import statistics as st
from alexcore.records.record import Record

RATE = 50.0


def record(n, noise, maneuvers=(), seed=0):
    t = np.arange(n) / RATE
    rng = np.random.default_rng(seed)
    u = np.where((t % 20) < 5, 0.2, 0.0) * np.sign(np.sin(2 * np.pi * t / 40) + 1e-9)   # turns both ways
    data = pd.DataFrame({"t": t, "delta_l": np.clip(-u, 0, None), "delta_r": np.clip(u, 0, None),
                         "p": rng.normal(0, 1, n)})
    meta = {"format": "alex-flight-record/1", "flight": f"r{seed}", "rate_hz": RATE, "noise_std": {"p": noise},
            "maneuvers": [{"name": f"m{i}", "t_start": a, "t_end": b} for i, (a, b) in enumerate(maneuvers)]}
    return Record(data, meta)


def runs_of(rec, residual):
    """[(record, measured, simulated)] whose residual measured - simulated is the given one."""
    return [(rec, residual[:, None], np.zeros((len(residual), 1)))]


@pytest.mark.parametrize("stated", [0.5, 1.0, 2.0])
def test_the_noise_floor_is_measured_not_taken_from_noise_std(stated):
    rec = record(6000, stated)
    e = np.random.default_rng(1).normal(0, 1.0, 6000)   # true noise 1, whatever is stated
    runs = runs_of(rec, e)
    floor = st.noise_floor(runs, ["p"])[0][0]
    assert floor == pytest.approx(1.0 / stated ** 2, rel=0.05)
    z = st.z2(runs, ["p"])
    gap = st.remaining_gap(st.blocks(runs, ["p"]), z, st.noise_floor(runs, ["p"]), np.random.default_rng(0))
    assert not gap["significant"] and abs(gap["ratio"] - 1.0) < 0.05


def test_a_slow_misfit_is_a_gap_above_the_floor():
    rec = record(6000, 1.0)
    t = rec.t
    e = np.random.default_rng(2).normal(0, 1.0, 6000) + 0.8 * np.sin(2 * np.pi * 0.05 * t)
    runs = runs_of(rec, e)
    floor = st.noise_floor(runs, ["p"])
    assert floor[0][0] == pytest.approx(1.0, rel=0.05)   # the slow part does not raise the floor
    gap = st.remaining_gap(st.blocks(runs, ["p"]), st.z2(runs, ["p"]), floor, np.random.default_rng(0))
    assert gap["significant"] and gap["ratio_lower"] > 1.2


def test_a_reference_of_the_models_own_flights_is_asked_only_for_a_gap_and_can_explain_it():
    """With process noise in the model its filter's innovations are coloured even when the model is
    right: the gap stands only above every ratio of the model's own flights, and those flights (the
    costly part) are flown only when the gap is otherwise significant."""
    rec = record(6000, 1.0)
    e = np.random.default_rng(2).normal(0, 1.0, 6000) + 0.8 * np.sin(2 * np.pi * 0.05 * rec.t)
    runs = runs_of(rec, e)
    args = (st.blocks(runs, ["p"]), st.z2(runs, ["p"]), st.noise_floor(runs, ["p"]))
    ratio = st.remaining_gap(*args, np.random.default_rng(0))["ratio"]
    asked = []
    for ref, significant in [([1.0, 1.05], True), ([1.1, ratio + 0.1, 1.2], False), ([], True)]:
        gap = st.remaining_gap(*args, np.random.default_rng(0), lambda r=ref: asked.append(r) or r)
        assert gap["significant"] is significant and gap["reference_ratios"] == ref
    assert len(asked) == 3
    white = runs_of(rec, np.random.default_rng(3).normal(0, 1.0, 6000))
    gap = st.remaining_gap(st.blocks(white, ["p"]), st.z2(white, ["p"]), st.noise_floor(white, ["p"]),
                           np.random.default_rng(0), lambda: asked.append("white") or [])
    assert not gap["significant"] and "white" not in asked and "reference_ratios" not in gap


def test_blocks_follow_the_maneuvers_or_the_residuals_colour():
    rec = record(6000, 1.0, maneuvers=[(0, 30), (30, 80), (80, 119.9)])
    e = np.random.default_rng(3).normal(0, 1.0, 6000)
    assert [b.name for b in st.blocks(runs_of(rec, e), ["p"])] == ["m0", "m1", "m2"]
    bare = record(6000, 1.0)
    white = st.blocks(runs_of(bare, e), ["p"])
    assert white[0].t_end - white[0].t_start == pytest.approx(2.0)   # white: the shortest block
    # first-order coloured noise with a 2 s time constant: blocks of about 2 x 2 s
    a = np.exp(-1 / (2.0 * RATE))
    c = np.zeros(6000)
    w = np.random.default_rng(4).normal(0, 1, 6000)
    for k in range(1, 6000):
        c[k] = a * c[k - 1] + w[k]
    coloured = st.blocks(runs_of(bare, c), ["p"])
    assert 3.0 < coloured[0].t_end - coloured[0].t_start < 6.0
    assert all(b.mask.sum() > 0 for b in coloured) and sum(b.mask.sum() for b in coloured) == 6000


def test_the_input_driven_share_tells_a_response_to_the_inputs_from_gusts():
    train, holdout = record(6000, 1.0, seed=5), record(6000, 1.0, seed=6)
    def response(rec):   # a lagged first-order response to the asymmetric stroke
        u = rec.channel("delta_r") - rec.channel("delta_l")
        y = np.zeros(len(u))
        for k in range(1, len(u)):
            y[k] = 0.97 * y[k - 1] + 0.3 * u[k - 1]
        return 20 * y
    noise = lambda s: np.random.default_rng(s).normal(0, 1, 6000)
    driven = st.input_driven_share(runs_of(train, response(train) + noise(7)), runs_of(holdout, response(holdout) + noise(8)), ["p"])
    assert driven["share"] > 0.5
    gusty = lambda s: np.convolve(np.random.default_rng(s).normal(0, 3, 6000), np.ones(100) / 10, "same")
    random = st.input_driven_share(runs_of(train, gusty(9)), runs_of(holdout, gusty(10)), ["p"])
    assert random["share"] < 0.1


def test_the_input_driven_share_finds_a_misfit_that_is_a_function_of_the_motion():
    """A residual quadratic in the rate of a lightly damped simulated mode (a drag on the twist
    rate), whose ringing outlasts the strokes' 8 s of lags: a linear response to the lagged
    strokes misses most of it, the motion family finds it, and gusts on top of the same
    simulated motion are still not taken for it."""
    def strokes(seed):   # 2 s turns either way at random times: the ringing's history differs each time
        rec = record(6000, 1.0, seed=seed)
        rng = np.random.default_rng(seed)
        u = np.zeros(6000)
        for start in rng.choice(np.arange(0, 5900, 100), 25, replace=False):
            u[start:start + 100] = rng.choice([-0.2, 0.2])
        rec.data["delta_l"], rec.data["delta_r"] = np.clip(-u, 0, None), np.clip(u, 0, None)
        return rec
    train, holdout = strokes(11), strokes(12)
    def mode(rec):   # the model's simulated twist rate: a 0.4 Hz mode rung by the asymmetric stroke
        u = rec.channel("delta_r") - rec.channel("delta_l")
        w, zeta, dt = 2 * np.pi * 0.4, 0.01, 1 / RATE
        x, v, y = 0.0, 0.0, np.zeros(len(u))
        for k in range(len(u)):
            v += dt * (-2 * zeta * w * v - w * w * x + w * w * 5 * u[k])
            x += dt * v
            y[k] = v / w
        return y
    noise = lambda s: np.random.default_rng(s).normal(0, 1, 6000)
    def runs(rec, residual):
        Y = mode(rec)[:, None]
        return [(rec, Y + residual[:, None], Y)]
    drag = lambda rec: 3.0 * mode(rec) ** 2
    driven = st.input_driven_share(runs(train, drag(train) + noise(13)), runs(holdout, drag(holdout) + noise(14)), ["p"])
    assert driven["by"]["motion"] > 0.5 and driven["by"]["inputs"] < 0.5
    assert driven["share"] == max(driven["by"].values())
    gusty = lambda s: np.convolve(np.random.default_rng(s).normal(0, 3, 6000), np.ones(100) / 10, "same")
    random = st.input_driven_share(runs(train, gusty(15)), runs(holdout, gusty(16)), ["p"])
    assert random["share"] < 0.1
