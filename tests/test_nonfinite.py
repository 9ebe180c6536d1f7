"""Numbers never silently wrong: inputs that would give an infinite cost, a NaN model, a record too short
for its parameters or strokes beyond the actuator's travel end in an error (or a fit reported as not
converged) that names the channel, the time or the parameter values."""
import math

import numpy as np
import pytest

import alexcore as ac
from alexcore.fitting.flight_fit import fit_records
from alexcore.mechanics.flight import Flight
from alexcore.records.synthetic import simulate_record
from alexcore.records.record import Record


@pytest.fixture(scope="module")
def record():
    rec, _ = simulate_record("A", duration=20.0, seed=5, name="short", progress=None)
    return rec


def with_data(rec, data):
    return Record(data, dict(rec.meta))


def test_a_measurement_whose_square_overflows_names_channel_and_time(record):
    data = record.data.copy()
    data.loc[100:109, "p"] = 1e300   # ten rows; the mean square overflows, the cost would be inf
    with pytest.raises(ValueError, match=r"'p'.*overflows.*1e\+300 at sample 100 \(t = 2 s\)"):
        fit_records([with_data(record, data)], params=["Cnda"], progress=False)


def test_a_one_row_record_is_refused(record):
    with pytest.raises(ValueError, match="too short: 6 valid samples for 7 estimated values"):
        fit_records([Record(record.data.iloc[:1], dict(record.meta, maneuvers=[]))], params=["Cnda"],
                    channels=list("pqr") + ["ax", "ay", "az"], progress=False)


def test_strokes_beyond_the_actuator_travel_are_refused():
    flight = Flight.build()
    t = np.arange(0.0, 5.0, 0.02)
    hundred = np.where(t >= 1.0, 100.0, 0.0)
    with pytest.raises(ValueError, match=r"delta_r = 100 m at t = 1 s is outside the actuator's stroke range "
                                         r"\[-0.05, 1\] m"):
        flight.simulate(t, 0.0, hundred)
    gap = np.where(np.isclose(t, 2.0), np.nan, 0.1)
    with pytest.raises(ValueError, match="'delta_l' is not finite at t = 2"):
        flight.simulate(t, gap, 0.1)


# A first-order model x' = a x + u whose f is NaN for a > -1 (say a table's edge): the data were made
# with a = -0.9, beyond it. The fit used to end "converged" at a = -1.0 with a std of 0.005.
def first_order(nan_above):
    def f(t, x, u, p):
        return [math.nan] if p.a > nan_above else [p.a * x[0] + u[0]]
    return ac.StateSpaceModel(["x"], ["u"], ["x"], {"a": -3.0}, f, lambda t, x, u, p: [x[0]], [0.0])


def data(a=-0.9):
    t = np.arange(0.0, 20.0, 0.05)
    u = np.where((t % 6.0) < 3.0, 1.0, -1.0)[:, None]
    y = first_order(math.inf).simulate(t, u, p={"a": a})
    return t, u, y + np.random.default_rng(3).normal(scale=0.01, size=y.shape)


def test_a_fit_fenced_in_by_nan_model_outputs_is_not_converged():
    t, u, y = data()
    r = ac.fit(first_order(-1.0), t, u, y, params=["a"], progress=False)
    assert not r.converged
    assert any("cannot be evaluated" in w for w in r.warnings), r.warnings
    assert any("could not be evaluated" in w and "a = " in w for w in r.warnings), r.warnings
    # With the edge beyond the optimum, the trial points past it are rejected and reported, and the
    # fit converges to the truth: no false alarm.
    inside = ac.fit(first_order(-0.5), t, u, y, params=["a"], progress=False)
    assert inside.converged and abs(inside.parameters["a"].value + 0.9) < 3 * inside.parameters["a"].std
    assert any("could not be evaluated" in w for w in inside.warnings), inside.warnings


def test_an_infinite_measurement_names_channel_and_time():
    t, u, y = data()
    y[40, 0] = math.inf
    with pytest.raises(ac.ModelError, match=r"'x' is infinite at sample 40 \(t = 2 s\)"):
        ac.fit(first_order(math.inf), t, u, y, params=["a"], progress=False)


def test_a_parameter_that_is_not_finite_is_named():
    flight = Flight.build()
    t = np.arange(0.0, 2.0, 0.02)
    trim = flight.trim(0.0, 0.0)
    with pytest.raises(ac.ModelError, match="parameter 'Cnda' is nan"):
        flight.simulate(t, 0.1, 0.0, x0=trim, params={"Cnda": math.nan})
    with pytest.raises(ac.ModelError, match="parameter 'CLa' is inf"):
        flight.trim(0.0, 0.0, params={"CLa": math.inf})
