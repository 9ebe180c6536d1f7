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
    model, _, _ = _record_problem(flight, rec, M, Y, CHANNELS, ())
    return flight, fitted, theta, M, Y, model, record_filter(flight, rec, fitted, CHANNELS, sigma, model)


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
    Q, P0 = np.tensordot(s2, model.Q[0], 1), np.tensordot(s2, model.P0, 1)
    R = np.array([rec.noise_std[c] ** 2 for c in CHANNELS])
    good = dict(record=sim, starts=[0], Phi=model.Phi[:1], Q=[Q], C=model.C[:1], N=model.N[:1], P0=P0, R=R,
                basis=model.basis, H=model.H, gust_inputs=gusts, vn=-1, ve=-1, psi=rec.channel("psi"), measured=M)
    _core.FlightFilterSimulator(**good)
    for change, words in [(dict(H=model.H[:2]), "H must be 3"), (dict(measured=M[:-1]), "measurements must be"),
                          (dict(basis=model.basis[:, :-1]), "basis must be"), (dict(R=-R), "R must hold"),
                          (dict(vn=0), "vn and ve come together"), (dict(C=[model.C[0][:-1]]), "C must"),
                          (dict(starts=[0, 5]), "one Phi, Q and C per segment"),
                          (dict(starts=[0, 5], Phi=model.Phi[:1] * 2, Q=[Q] * 2, C=model.C[:1] * 2),
                           "one N per segment"),
                          (dict(starts=[3]), "first segment starting at sample 0"),
                          (dict(starts=[0, len(M)], Phi=model.Phi[:1] * 2, Q=[Q] * 2, C=model.C[:1] * 2,
                                N=model.N[:1] * 2), "segment starts must increase within the record")]:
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


def test_linearisations_along_the_flight_share_the_trim_coordinates():
    """linearize(near=N): the reduced coordinates nearest to N. At the trim itself they are N, so the
    piecewise model at a trim point is the trim's model; in a turn they stay close to N while the
    basis chosen freely (an SVD's) need not."""
    from alexcore.diagnosis.turbulence import Point, residual_model, residual_model_along
    from alexcore.records.sensors import meta_for_channels, record_meta_template
    flight = Flight.build()
    trim, p = flight.trim(), flight.parameter_vector()
    table = flight.input_table([0.0, 1.0], [0.0, 0.0], [0.0, 0.0])
    base = _core.linearize(flight.system, p, table, 0.0, trim.q, trim.v)
    same = _core.linearize(flight.system, p, table, 0.0, trim.q, trim.v, near=base["N"])
    assert np.allclose(same["N"], base["N"], atol=1e-12) and np.allclose(same["A"], base["A"], atol=1e-9)
    t = np.arange(0.0, 6.0, 0.02)
    tr = flight.simulate(t, np.where(t > 1.0, 0.15, 0.0), 0.0, x0=trim)
    table = flight.input_table([0.0, 1.0], [0.15, 0.15], [0.0, 0.0])
    turn = _core.linearize(flight.system, p, table, 0.0, tr.q[-1], tr.v[-1], near=base["N"])
    N = turn["N"]
    assert np.allclose(N.T @ N, np.eye(N.shape[1]), atol=1e-10)
    assert np.linalg.norm(N - base["N"]) < 0.2
    with pytest.raises(ac.ModelError, match="basis to stay near"):
        _core.linearize(flight.system, p, table, 0.0, tr.q[-1], tr.v[-1], near=base["N"][:, :-1])
    meta = meta_for_channels(record_meta_template(), CHANNELS)
    one = residual_model(flight, trim, meta, CHANNELS, 0.02, 1e-5)
    along = residual_model_along(flight, trim, [0], [Point(trim.q, trim.v, 0.0, 0.0)], meta, CHANNELS, 0.02, 1e-5)
    assert np.allclose(along.Phi[0], one.Phi[0], atol=1e-8) and np.allclose(along.C[0], one.C[0], atol=1e-6)


def test_the_fit_command_fits_by_filter_error_beside_output_error(short_turbulent, tmp_path):
    """alexcore fit --method filter-error on 30 s of light turbulence: fit.json holds both fits and
    the gust intensities; the filter error's Cnr is within 3 of its std of the truth (alexcore's
    nominal value) with a tighter bound than output error's, whose residuals carry the gusts."""
    import json
    from alexcore.cli import main
    ac.write_record(short_turbulent, tmp_path / "rec")
    assert main(["fit", str(tmp_path / "rec"), "--params", "Cnr", "--method", "filter-error", "--out",
                 str(tmp_path / "out")]) == 0
    js = json.loads((tmp_path / "out" / "fit.json").read_text())
    assert js["method"] == "filter-error" and (tmp_path / "out" / "fit.png").exists()
    assert set(js["process_noise"]) == {"sigma_u_ms", "sigma_v_ms", "sigma_w_ms"}
    truth = Flight.build().parameters["Cnr"]
    fe, oe = js["parameters"]["Cnr"], js["output_error"]["parameters"]["Cnr"]
    assert abs(fe["value"] - truth) < 3 * fe["std"], (fe, truth)
    assert fe["std"] < 0.5 * oe["std"], (fe, oe)
