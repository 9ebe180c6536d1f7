"""The Cramer-Rao bounds corrected for coloured residuals (Morelli & Klein; SIDPAC's m_colores):
the C++ sum against a direct transcription of SIDPAC's double loop, the plain bounds kept for
white residuals, and a Monte Carlo with coloured measurement noise where the plain bounds are
too small and the corrected ones are not."""
import numpy as np

import alexcore as ac
from alexcore import _core
from test_estimation_statespace import START, TRUE, longitudinal_model, manoeuvre


def sidpac_middle(G, E, max_lag=0):
    """sum_k sum_l G_k^T Rvv(l - k) G_l with the unbiased correlation estimate, literally (with
    max_lag > 0: lags up to it, Bartlett-weighted), Rvv diagonal as the likelihood's R (SIDPAC's
    commented-out variant)."""
    N, nc = E.shape
    ok = (~np.isnan(E)).astype(float)
    e = np.where(ok > 0, E, 0.0)
    Gk = np.stack(G, axis=1)   # N x channels x parameters
    B = np.zeros((Gk.shape[2],) * 2)
    for m in range(-(N - 1), N):
        if max_lag and abs(m) > max_lag:
            continue
        a, b = (slice(0, N - m), slice(m, N)) if m >= 0 else (slice(-m, N), slice(0, N + m))
        pairs = ok[a].T @ ok[b]
        r = np.diag(np.diag(np.divide(e[a].T @ e[b], pairs, out=np.zeros((nc, nc)), where=pairs > 0)))
        weight = 1.0 - abs(m) / (max_lag + 1) if max_lag else 1.0
        B += weight * np.einsum("kap,ab,kbq->pq", Gk[a], r, Gk[b])
    return B


def random_problem(N=240, seed=1):
    rng = np.random.default_rng(seed)
    G = [rng.standard_normal((N, 4)) for _ in range(3)]
    E = rng.standard_normal((N, 3))
    E[:, 1] = np.convolve(E[:, 1], np.ones(5) / 5, mode="same")   # coloured, and correlated with nothing
    E[:, 2] += 0.5 * E[:, 0]                                       # a cross-correlation, not used
    E[7, 2] = E[100:110, 0] = np.nan
    for c, g in enumerate(G):
        g[np.isnan(E[:, c])] = 0.0
    return G, E


def test_middle_term_equals_sidpac_double_loop():
    G, E = random_problem()
    for max_lag in (0, 12):
        expected = sidpac_middle(G, E, max_lag)
        np.testing.assert_allclose(_core.colored_information(G, E, [], max_lag), expected,
                                   rtol=1e-10, atol=1e-10 * np.abs(expected).max())


def test_records_are_not_correlated_with_each_other():
    G, E = random_problem()
    split = [g[:150] for g in G], E[:150], [g[150:] for g in G], E[150:]
    expected = sidpac_middle(split[0], split[1]) + sidpac_middle(split[2], split[3])
    together = _core.colored_information(G, E, [150], 0)
    np.testing.assert_allclose(together, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    assert not np.allclose(together, _core.colored_information(G, E, [], 0))


def test_automatic_lags_follow_the_residual_correlation():
    """Default lags: twice the decorrelation lag, Bartlett-weighted; for white residuals that is
    a lag or two, so B is close to the white-noise information sum_k G_k^T R G_k."""
    rng = np.random.default_rng(4)
    G = [rng.standard_normal((2000, 2)) for _ in range(2)]
    E = rng.standard_normal((2000, 2))
    white = sum(g.T @ g for g in G)
    np.testing.assert_allclose(_core.colored_information(G, E, []), white, rtol=0.1, atol=0.1 * np.abs(white).max())
    smooth = np.stack([np.convolve(e, np.ones(9) / 3, mode="same") for e in E.T], axis=1)   # correlated 8 lags

    def decorrelation_lag(e):
        r = np.array([e[:len(e) - m] @ e[m:] / (len(e) - m) for m in range(len(e) // 2)])
        return int(np.argmax(np.abs(r[1:]) < 0.05 * r[0])) + 1

    lags = 2 * max(decorrelation_lag(e) for e in smooth.T)
    assert 16 <= lags <= 30
    expected = sidpac_middle(G, smooth, lags)
    np.testing.assert_allclose(_core.colored_information(G, smooth, []), expected, rtol=1e-9)


def test_bad_shapes_are_refused():
    G, E = random_problem()
    for args in ((G[:2], E, []), (G, E, [500]), (G, E, [100, 50]), ([G[0][:10]] + G[1:], E, [])):
        try:
            _core.colored_information(*args)
        except ValueError as e:
            assert "colored_information" in str(e)
        else:
            raise AssertionError(f"accepted {[getattr(a, 'shape', a) for a in args]}")


def ar1_noise(rng, shape, rho, std):
    """Stationary AR(1) noise of the given std per column (correlation rho per sample)."""
    w = rng.standard_normal(shape) * std * np.sqrt(1 - rho**2)
    x = np.empty(shape)
    x[0] = rng.standard_normal(shape[1]) * std
    for k in range(1, shape[0]):
        x[k] = rho * x[k - 1] + w[k]
    return x


NOISE = np.array([0.05, 2e-3, 3e-3, 2e-3, 2e-2])
NAMES = ["Za", "Ma", "Mq", "Mde"]


def fits(t, u, rho, seeds):
    """Fits of NAMES (the other derivatives at their true values) to records with AR(1) noise."""
    y_true = longitudinal_model(TRUE).simulate(t, u)
    start = dict(TRUE, **{n: START[n] for n in NAMES})
    out = []
    for seed in seeds:
        y = y_true + ar1_noise(np.random.default_rng(seed), y_true.shape, rho, NOISE)
        out.append(ac.fit(longitudinal_model(start), t, u, y, params=NAMES, progress=False))
    return out


def test_white_residuals_keep_the_plain_bounds():
    t, u = manoeuvre(20.0)
    for r in fits(t, u, 0.0, [3, 4]):
        ratio = [r.parameters[n].std / r.parameters[n].cramer_rao_std for n in NAMES]
        assert all(0.85 < x < 1.15 for x in ratio), dict(zip(NAMES, ratio))


def test_coloured_noise_widens_the_bounds_to_the_scatter():
    t, u = manoeuvre(20.0)
    results = fits(t, u, 0.9, range(200, 216))
    est = np.array([[r.parameters[n].value for n in NAMES] for r in results])
    std = np.array([[r.parameters[n].std for n in NAMES] for r in results])
    plain = np.array([[r.parameters[n].cramer_rao_std for n in NAMES] for r in results])
    scatter = est.std(axis=0, ddof=1)
    # The plain bounds are several times too small with correlation 0.9 per sample; the
    # corrected ones agree with the scatter within what 16 seeds can tell (about +-35 %).
    assert np.all(scatter / plain.mean(axis=0) > 2.0), dict(zip(NAMES, scatter / plain.mean(axis=0)))
    ratio = scatter / std.mean(axis=0)
    assert np.all((ratio > 0.6) & (ratio < 1.6)), dict(zip(NAMES, ratio))
    z = (est - np.array([TRUE[n] for n in NAMES])) / std
    assert 0.85 <= np.mean(np.abs(z) <= 2.0) <= 1.0
