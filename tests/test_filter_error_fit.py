"""The filter-error fit of flight records (fitting/flight_filter_fit.py, C++ FlightFilterSimulator):
the DAE filter against output error where they must agree, bad input, and the fit on a turbulent record."""
import numpy as np
import pytest

import alexcore as ac
from alexcore import _core
from alexcore.config import settings
from alexcore.diagnosis.turbulence import _record_problem
from alexcore.fitting.flight_fit import _parameter_names, record_simulator, simulate_records
from alexcore.fitting.flight_filter_fit import record_filter
from alexcore.mechanics.flight import Flight

CHANNELS = list(settings("fitting")["channels"])


@pytest.fixture(scope="module")
def short_turbulent():
    """30 s of card A in light turbulence, simulated by alexcore (nominal parameters)."""
    rec, _ = ac.simulate_record("A", duration=30.0, seed=11, effects=["turbulence:w20_ms=7.7"], progress=None)
    return rec


def _filter(rec, sigma, fitted=("Cnr", "Clp")):
    flight = Flight.build()
    fitted = _parameter_names(flight, list(fitted))
    p0, names = flight.parameter_vector(), list(flight.system.parameter_names)
    theta = np.array([p0[names.index(n)] for n in fitted])
    (_, M, Y), = simulate_records(flight, [rec], dict(zip(fitted, theta)), CHANNELS)
    model, _, _ = _record_problem(flight, flight.trim(), rec, M, Y, CHANNELS, 1e-5, ())
    return flight, fitted, theta, M, Y, model, record_filter(flight, rec, fitted, CHANNELS, model, sigma)


def test_without_process_noise_the_filter_is_output_error(short_turbulent):
    """Gusts of 1e-6 m/s: the gains vanish, so the one-step predictions are the open-loop simulation
    restarted at every sample, the innovations output error's residuals and the whitened innovations
    those residuals over noise_std."""
    rec = short_turbulent
    _, _, theta, M, Y, _, f = _filter(rec, [1e-6] * 3)
    out = f.run(theta)
    E, inn = M - Y, out["innovations"]
    noise = np.array([rec.noise_std[c] for c in CHANNELS])
    assert np.array_equal(np.isnan(inn), np.isnan(M))
    for j, c in enumerate(CHANNELS):
        ok = ~np.isnan(E[:, j])
        scale = np.sqrt(np.mean(E[ok, j] ** 2))
        # the restarts at order 1 and the continuous run differ by the integrator's tolerance
        d = inn[ok, j] - E[ok, j]
        assert np.sqrt(np.mean(d ** 2)) < 0.01 * scale and np.max(np.abs(d)) < 0.05 * scale, c
        assert np.allclose(out["whitened"][ok, j], inn[ok, j] / noise[j], rtol=1e-6, atol=1e-9), c
    assert np.allclose(-f.simulate(theta), out["whitened"], equal_nan=True)


def test_the_filter_follows_the_gusts_that_output_error_cannot(short_turbulent):
    """With the gust intensities of the record's turbulence the predictions stay with the measurements:
    the whitened innovations are within a few times the size the filter expects (mean square 1; r
    stays at ~2.4, docs/estimation.md), where the residuals of the open-loop simulation are many
    times the sensor noise."""
    rec = short_turbulent
    _, _, theta, M, Y, _, f = _filter(rec, [0.77] * 3)
    out = f.run(theta)
    noise = np.array([rec.noise_std[c] for c in CHANNELS])
    oe = np.nanmean(((M - Y) / noise) ** 2, axis=0)
    fe = np.nanmean(out["whitened"] ** 2, axis=0)
    assert np.all(fe < 3.0), dict(zip(CHANNELS, fe))
    assert np.all(fe < oe), dict(zip(CHANNELS, fe / oe))
    gusty = oe > 5.0   # the rates, roll and side force: there the gusts dominate output error's residuals
    assert gusty.sum() >= 3 and np.all(fe[gusty] < 0.2 * oe[gusty]), dict(zip(CHANNELS, fe / oe))
    assert np.isfinite(out["neg_log_likelihood"]) and out["steps"] > len(rec.t)


def test_a_malformed_filter_model_is_refused_naming_what(short_turbulent):
    rec = short_turbulent
    flight, fitted, theta, M, _, model, _ = _filter(rec, [0.5] * 3)
    sim = record_simulator(flight, rec, fitted, CHANNELS, jacobian="differences")
    names = list(flight.system.input_names)
    gusts = [names.index(g) for g in ("gust_u", "gust_v", "gust_w")]
    s2 = np.full(3, 0.25)
    Q, P0 = np.tensordot(s2, model.Q, 1), np.tensordot(s2, model.P0, 1)
    R = np.array([rec.noise_std[c] ** 2 for c in CHANNELS])
    good = dict(record=sim, Phi=model.Phi, Q=Q, P0=P0, C=model.C, R=R, basis=model.basis, N=model.N, H=model.H,
                gust_inputs=gusts, vn=-1, ve=-1, psi=rec.channel("psi"), measured=M)
    _core.FlightFilterSimulator(**good)
    for change, words in [(dict(H=model.H[:2]), "H must be 3"), (dict(measured=M[:-1]), "measurements must be"),
                          (dict(basis=model.basis[:, :-1]), "basis must be"), (dict(R=-R), "R must hold"),
                          (dict(vn=0), "vn and ve come together"), (dict(C=model.C[:-1]), "C must have")]:
        with pytest.raises(ac.ModelError, match=words):
            _core.FlightFilterSimulator(**(good | change))
    with pytest.raises(ac.ModelError, match="theta has the wrong size"):
        _core.FlightFilterSimulator(**good).run(theta[:-1])


def test_the_fit_command_refuses_filter_error_with_the_structure_check(short_turbulent, tmp_path, capsys):
    from alexcore.cli import main
    ac.write_record(short_turbulent, tmp_path / "rec")
    assert main(["fit", str(tmp_path / "rec"), "--method", "filter-error", "--structure-check", "--out",
                 str(tmp_path / "out")]) == 2
    assert "structure-check runs output-error fits" in capsys.readouterr().err
    assert not (tmp_path / "out" / "fit.json").exists()
