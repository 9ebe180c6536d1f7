"""Output-error estimation of StateSpaceModels on data simulated with known derivatives:
recovery within the Cramer-Rao bounds, a small Monte Carlo, identifiability checks and bad input."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import alexcore as ac

G = 9.81
TRUE = dict(Xu=-0.045, Xa=2.5, Zu=-0.4, Za=-1.4, Zde=-0.12, Ma=-5.0, Mq=-1.8, Mde=-7.0)
NOISE = np.array([0.05, 2e-3, 3e-3, 2e-3, 2e-2])      # V, alpha, q, theta, qdot
V0 = 60.0


def longitudinal_f(t, x, u, p):
    """Linear short-period + phugoid motion: x = [dV, alpha, q, theta], u = [elevator]."""
    dV, a, q, th = x
    return [p["Xu"] * dV + p.Xa * a - G * th,
            p.Zu * dV / V0 + p.Za * a + q + p.Zde * u[0],
            p.Ma * a + p.Mq * q + p.Mde * u[0],
            q]


def longitudinal_h(t, x, u, p):
    dV, a, q, th = x
    return [dV, a, q, th, p.Ma * a + p.Mq * q + p.Mde * u[0]]


def longitudinal_model(start):
    return ac.StateSpaceModel(states=["V", "alpha", "q", "theta"], inputs=["de"],
                              outputs=["V", "alpha", "q", "theta", "qdot"], parameters=start,
                              f=longitudinal_f, h=longitudinal_h, x0=[0.0, 0.0, 0.0, 0.0])


def manoeuvre(duration=30.0, dt=0.05):
    """A 3-2-1-1 elevator input followed by a pulse (excites both modes)."""
    t = np.arange(0.0, duration, dt)
    de = np.zeros_like(t)
    for start, width, sign in ((1.0, 1.5, 1), (2.5, 1.0, -1), (3.5, 0.5, 1), (4.0, 0.5, -1), (12.0, 2.0, 1)):
        de[(t >= start) & (t < start + width)] = 0.02 * sign
    return t, de[:, None]


def measured(t, u, seed, x0=None):
    y = longitudinal_model(TRUE).simulate(t, u, x0=x0)
    return y + np.random.default_rng(seed).normal(size=y.shape) * NOISE


START = {k: 1.25 * v for k, v in TRUE.items()}


def test_integrator_matches_scipy_solve_ivp():
    t, u = manoeuvre(10.0)
    model = longitudinal_model(TRUE)
    y = model.simulate(t, u, x0=[1.0, 0.01, 0.0, 0.0])
    p = ac.Parameters(model.parameters, model.parameters.values())
    sol = solve_ivp(lambda s, x: longitudinal_f(s, x, [np.interp(s, t, u[:, 0])], p), (t[0], t[-1]),
                    [1.0, 0.01, 0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-12, max_step=0.01)
    # RK4 over a kink of the piecewise-linear input is accurate to O(dt^2) locally.
    assert np.max(np.abs(y[:, :4] - sol.y.T)) < 2e-4 * np.max(np.abs(sol.y))


def test_recovers_derivatives_within_three_cramer_rao_std():
    t, u = manoeuvre()
    y = measured(t, u, seed=1)
    seen = []
    result = ac.fit(longitudinal_model(START), t, u, y, params=list(TRUE), progress=seen.append)
    assert result.converged and result.cost < result.cost_initial
    assert len(seen) == len(result.history) and len(seen) >= result.iterations > 2
    for name, value in TRUE.items():
        e = result.parameters[name]
        assert 0 < e.std < 0.5 * abs(value), name
        assert abs(e.value - value) < 3 * e.std, (name, e.value, value, e.std)
    assert result.correlation.shape == (len(TRUE), len(TRUE))
    assert np.allclose(np.diag(result.correlation), 1.0)
    np.testing.assert_allclose(np.sqrt(np.diag(result.R)), NOISE, rtol=0.15)
    assert result.residuals.shape == y.shape
    # White measurement noise leaves white residuals.
    assert min(c.ljung_box_p for c in result.channels.values()) > 1e-3
    assert not result.rank_deficient
    assert "CLa" not in str(result) and "Mde" in str(result)


def test_monte_carlo_scatter_matches_cramer_rao_bounds():
    """Over seeds, the scatter of the estimates is what the Cramer-Rao bounds predict
    (within a factor 2.5: six seeds only)."""
    t, u = manoeuvre(20.0)
    names = list(TRUE)
    estimates, bounds = [], []
    for seed in range(6):
        r = ac.fit(longitudinal_model(START), t, u, measured(t, u, seed=100 + seed), params=names, progress=False)
        assert r.converged
        estimates.append([r.parameters[n].value for n in names])
        bounds.append([r.parameters[n].std for n in names])
    estimates, bounds = np.array(estimates), np.array(bounds)
    ratio = estimates.std(axis=0, ddof=1) / bounds.mean(axis=0)
    assert np.all((ratio > 1 / 2.5) & (ratio < 2.5)), dict(zip(names, ratio))
    z = (estimates - np.array([TRUE[n] for n in names])) / bounds
    assert 0.5 < np.sqrt(np.mean(z ** 2)) < 1.6


def test_several_records_share_derivatives_with_their_own_initial_state_and_bias():
    def h_biased(t, x, u, p):
        y = longitudinal_h(t, x, u, p)
        y[1] += p.b_alpha
        return y

    t, u = manoeuvre(20.0)
    start = dict(START, b_alpha=0.0)
    model = ac.StateSpaceModel(states=["V", "alpha", "q", "theta"], inputs=["de"],
                               outputs=["V", "alpha", "q", "theta", "qdot"], parameters=start,
                               f=longitudinal_f, h=h_biased, x0=[0.0] * 4)
    y1 = measured(t, u, seed=5, x0=[2.0, 0.0, 0.0, 0.0])
    y2 = measured(t, -u, seed=6)
    y1[:, 1] += 0.01                   # a vane bias on the first flight only
    y2[100:140, 2] = np.nan            # a dropout
    r = ac.fit(model, [t, t], [u, -u], [y1, y2], params=list(TRUE) + ["b_alpha"], per_record=["b_alpha"],
               estimate_x0=["V"], progress=False)
    assert r.converged
    assert r.names[-4:] == ["b_alpha[0]", "x0.V[0]", "b_alpha[1]", "x0.V[1]"]
    for name, truth in [("b_alpha[0]", 0.01), ("b_alpha[1]", 0.0), ("x0.V[0]", 2.0), ("x0.V[1]", 0.0),
                        ("Ma", TRUE["Ma"]), ("Mde", TRUE["Mde"])]:
        e = r.parameters[name]
        assert abs(e.value - truth) < 3.5 * e.std, (name, e.value, truth, e.std)
    assert isinstance(r.residuals, list) and np.isnan(r.residuals[1][100:140, 2]).all()


def test_product_of_two_parameters_is_reported_highly_correlated():
    def f(t, x, u, p):
        xd = longitudinal_f(t, x, u, p)
        xd[2] += (p.k1 * p.k2 - 1.0) * x[1] * TRUE["Ma"]    # Ma enters only as Ma * k1 * k2
        return xd

    t, u = manoeuvre(20.0)
    y = measured(t, u, seed=2)
    model = ac.StateSpaceModel(["V", "alpha", "q", "theta"], ["de"], ["V", "alpha", "q", "theta", "qdot"],
                               dict(TRUE, k1=1.3, k2=0.9), f, longitudinal_h, [0.0] * 4)
    r = ac.fit(model, t, u, y, params=["k1", "k2", "Mq"], progress=False)
    pairs = {(a, b): rho for a, b, rho in r.highly_correlated}
    assert abs(pairs[("k1", "k2")]) > 0.99
    assert any("k1" in w and "k2" in w for w in r.warnings)
    assert abs(r.parameters["k1"].value * r.parameters["k2"].value - 1.0) < 0.05


def test_parameter_without_effect_gives_rank_deficiency_not_a_crash():
    t, u = manoeuvre(15.0)
    y = measured(t, u, seed=3)
    model = longitudinal_model(dict(START, unused=1.0))
    r = ac.fit(model, t, u, y, params=["Ma", "Mq", "unused"], progress=False)
    assert r.rank_deficient and r.unidentifiable == ["unused"]
    assert math.isinf(r.parameters["unused"].std)
    assert all(np.isfinite(r.parameters[n].std) and r.parameters[n].std > 0 for n in ("Ma", "Mq"))
    assert np.all(np.diag(r.covariance) >= 0)
    assert any("rank deficient" in w for w in r.warnings)


def test_diverging_trial_simulations_are_backed_off():
    """f blows up for Ma above -3 (an unstable trial); the fit must reject those steps and converge."""
    blowups = []

    def f(t, x, u, p):
        if p.Ma > -3.0:
            blowups.append(p.Ma)
            return [math.inf] * 4
        return longitudinal_f(t, x, u, p)

    t, u = manoeuvre(15.0)
    y = measured(t, u, seed=4)
    model = ac.StateSpaceModel(["V", "alpha", "q", "theta"], ["de"], ["V", "alpha", "q", "theta", "qdot"],
                               dict(TRUE, Ma=-20.0, Mq=-0.3), f, longitudinal_h, [0.0] * 4)
    r = ac.fit(model, t, u, y, params=["Ma", "Mq", "Mde"], progress=False)
    assert blowups, "the test did not provoke a diverging trial"
    assert any(not h["accepted"] for h in r.history)
    assert abs(r.parameters["Ma"].value - TRUE["Ma"]) < 3 * r.parameters["Ma"].std
    with pytest.raises(ac.SimulationError, match="start values"):
        ac.fit(ac.StateSpaceModel(["V", "alpha", "q", "theta"], ["de"], ["V", "alpha", "q", "theta", "qdot"],
                                  dict(TRUE, Ma=-2.0), f, longitudinal_h, [0.0] * 4), t, u, y, params=["Ma"],
               progress=False)


def test_an_error_raised_in_f_propagates_unchanged():
    calls = []

    def f(t, x, u, p):
        calls.append(t)
        if len(calls) > 5000:
            raise ZeroDivisionError("user bug in f")
        return longitudinal_f(t, x, u, p)

    t, u = manoeuvre(10.0)
    model = ac.StateSpaceModel(["V", "alpha", "q", "theta"], ["de"], ["V", "alpha", "q", "theta", "qdot"],
                               START, f, longitudinal_h, [0.0] * 4)
    with pytest.raises(ZeroDivisionError, match="user bug"):
        ac.fit(model, t, u, measured(t, u, seed=9), params=["Ma", "Mq"], progress=False)
    with pytest.raises(RuntimeError, match="stop"):
        ac.fit(longitudinal_model(START), t, u, measured(t, u, seed=9), params=["Ma"],
               progress=lambda info: (_ for _ in ()).throw(RuntimeError("stop")))


def test_bad_input_gives_clear_errors():
    t, u = manoeuvre(10.0)
    y = measured(t, u, seed=5)
    model = longitudinal_model(START)
    with pytest.raises(ac.ModelError, match="no parameter 'Cmq'"):
        ac.fit(model, t, u, y, params=["Cmq"], progress=False)
    y_gap = y.copy()
    y_gap[:, 4] = np.nan
    with pytest.raises(ac.ModelError, match="'qdot'.*no valid"):
        ac.fit(model, t, u, y_gap, params=["Ma"], progress=False)
    # ... but the same all-NaN column is fine when that channel is not used.
    r = ac.fit(model, t, u, y_gap, params=["Ma", "Mq", "Mde"], channels=["alpha", "q"], progress=False)
    assert r.converged and np.isnan(r.residuals[:, 4]).all()
    with pytest.raises(ac.ModelError, match="Ma.*outside its bounds"):
        ac.fit(model, t, u, y, params=["Ma"], bounds={"Ma": (-4.0, 0.0)}, progress=False)
    with pytest.raises(ac.ModelError, match="y must be"):
        ac.fit(model, t, u, y[:, :3], params=["Ma"], progress=False)
    with pytest.raises(ac.ModelError, match="unknown method"):
        ac.fit(model, t, u, y, params=["Ma"], method="least-squares", progress=False)
    assert model.parameters == START       # inputs untouched


def test_fit_plot_is_written_whole(tmp_path):
    t, u = manoeuvre(10.0)
    r = ac.fit(longitudinal_model(START), t, u, measured(t, u, seed=8), params=["Ma", "Mq"], progress=False)
    path = tmp_path / "fit.png"
    r.plot(path, t)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and list(tmp_path.iterdir()) == [path]


def test_bounds_fixed_noise_and_progress_lines(capfd):
    t, u = manoeuvre(15.0)
    y = measured(t, u, seed=6)
    r = ac.fit(longitudinal_model(START), t, u, y, params=["Ma", "Mq", "Mde"], bounds={"Ma": (-7.0, -5.6)},
               R={o: s * s for o, s in zip(["V", "alpha", "q", "theta", "qdot"], NOISE)})
    # The true Ma = -5 lies outside: the estimate stops at the bound, and says so.
    assert r.parameters["Ma"].value == pytest.approx(-5.6)
    assert "Ma is at its upper bound" in r.warnings
    np.testing.assert_allclose(np.diag(r.R), NOISE ** 2)
    err = capfd.readouterr().err
    assert err.count("[output-error] iteration") == len(r.history) > 2
