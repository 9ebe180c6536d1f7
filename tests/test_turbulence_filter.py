"""The pieces of the filter-error turbulence judgement (alexcore.diagnosis.turbulence): the C++
Kalman filter against a direct implementation, the Dryden shaping filters against the
MIL-F-8785C spectra, and the gust inputs of the linearised flight. The judgement on the dev
records is in test_diagnosis.py."""
import numpy as np
import pytest
import scipy.linalg

from alexcore import _core
from alexcore.diagnosis import CONFIG
from alexcore.mechanics.flight import Flight
from alexcore.records.sensors import dryden_psd, record_meta_template
from alexcore.diagnosis.turbulence import dryden_filters, flight_linearisation, seen_basis


def reference_filter(Phi, Q, C, R, Y, P0):
    """The textbook recursion, one sample at a time, valid channels only."""
    x, P = np.zeros(len(Phi)), P0.copy()
    nu_all, s_all, nll = np.full(Y.shape, np.nan), np.full(Y.shape, np.nan), 0.0
    for k in range(len(Y)):
        if k:
            x, P = Phi @ x, Phi @ P @ Phi.T + Q
        ok = np.isfinite(Y[k])
        if not ok.any():
            continue
        Cv = C[ok]
        nu = Y[k, ok] - Cv @ x
        S = Cv @ P @ Cv.T + np.diag(R[ok])
        K = np.linalg.solve(S, Cv @ P).T
        x, P = x + K @ nu, (np.eye(len(x)) - K @ Cv) @ P
        nll += 0.5 * nu @ np.linalg.solve(S, nu) + 0.5 * np.linalg.slogdet(S)[1]
        nu_all[k, ok], s_all[k, ok] = nu, np.diag(S)
    return nu_all, s_all, nll


def test_linear_filter_matches_the_textbook_recursion_with_missing_samples():
    rng = np.random.default_rng(3)
    n, ny, N = 4, 3, 300
    Phi = 0.9 * np.eye(n) + 0.05 * rng.standard_normal((n, n))
    G = 0.1 * rng.standard_normal((n, n))
    C, R, P0 = rng.standard_normal((ny, n)), np.array([0.1, 0.2, 0.3]), 0.5 * np.eye(n)
    Y = rng.standard_normal((N, ny))
    Y[rng.random((N, ny)) < 0.2] = np.nan
    Y[5] = np.nan                                   # a sample without any channel: prediction only
    f = _core.linear_filter_innovations([0], [Phi], [G @ G.T], [C], R, Y, np.zeros(n), P0)
    nu, s, nll = reference_filter(Phi, G @ G.T, C, R, Y, P0)
    np.testing.assert_allclose(f["innovations"], nu, atol=1e-12)
    np.testing.assert_allclose(f["innovation_variance"], s, rtol=1e-12)
    assert f["neg_log_likelihood"] == pytest.approx(nll, rel=1e-12)
    assert f["n_valid"] == np.isfinite(Y).sum()
    with pytest.raises(ValueError, match="R must hold one positive variance"):
        _core.linear_filter_innovations([0], [Phi], [G @ G.T], [C], -R, Y, np.zeros(n), P0)


def test_a_piecewise_linear_filter_switches_its_model_at_the_segment_starts():
    """Segment j's Phi, Q, C from sample starts[j] on: the prediction into sample k uses the model of
    sample k - 1, the update at k the model of k, as the textbook recursion run per segment."""
    rng = np.random.default_rng(4)
    n, ny, N, starts = 3, 2, 200, [0, 70, 150]
    Phi = [0.9 * np.eye(n) + 0.05 * rng.standard_normal((n, n)) for _ in starts]
    G = [0.1 * rng.standard_normal((n, n)) for _ in starts]
    Q = [g @ g.T for g in G]
    C = [rng.standard_normal((ny, n)) for _ in starts]
    R, P0 = np.array([0.1, 0.2]), 0.5 * np.eye(n)
    Y = rng.standard_normal((N, ny))
    Y[rng.random((N, ny)) < 0.1] = np.nan
    f = _core.linear_filter_innovations(starts, Phi, Q, C, R, Y, np.zeros(n), P0)
    seg = np.searchsorted(starts, np.arange(N), side="right") - 1
    x, P, nll = np.zeros(n), P0.copy(), 0.0
    for k in range(N):
        if k:
            j = seg[k - 1]
            x, P = Phi[j] @ x, Phi[j] @ P @ Phi[j].T + Q[j]
        ok = np.isfinite(Y[k])
        Cv = C[seg[k]][ok]
        nu = Y[k, ok] - Cv @ x
        S = Cv @ P @ Cv.T + np.diag(R[ok])
        K = np.linalg.solve(S, Cv @ P).T
        x, P = x + K @ nu, (np.eye(n) - K @ Cv) @ P
        nll += 0.5 * nu @ np.linalg.solve(S, nu) + 0.5 * np.linalg.slogdet(S)[1]
        np.testing.assert_allclose(f["innovations"][k, ok], nu, atol=1e-10)
    assert f["neg_log_likelihood"] == pytest.approx(nll, rel=1e-10)
    for bad, words in [(dict(starts=[0, 70]), "one Phi, Q and C per segment"),
                       (dict(starts=[1, 70, 150]), "first segment starting at sample 0"),
                       (dict(starts=[0, 150, 70]), "segment starts must increase"),
                       (dict(starts=[0, 70, N]), "segment starts must increase within the record"),
                       (dict(C=C[:2] + [C[2][:, :2]]), "C must be 2 x 3")]:
        a = dict(starts=starts, Phi=Phi, Q=Q, C=C) | bad
        with pytest.raises(ValueError, match=words):
            _core.linear_filter_innovations(a["starts"], a["Phi"], a["Q"], a["C"], R, Y, np.zeros(n), P0)


def test_dryden_filters_have_unit_variance_and_the_dryden_spectra():
    V = 10.7
    T = np.array([304.8, 200.0, 100.0]) / V
    F, G, H = dryden_filters(T)
    f = np.array([1e-3, 1e-2, 0.1, 1.0, 5.0])
    for i in range(3):
        P = scipy.linalg.solve_continuous_lyapunov(F, -np.outer(G[:, i], G[:, i]))
        assert (H @ P @ H.T)[i, i] == pytest.approx(1.0, rel=1e-12)
        gain = np.array([H[i] @ np.linalg.solve(2j * np.pi * fk * np.eye(5) - F, G[:, i]) for fk in f])
        np.testing.assert_allclose(2 * np.abs(gain) ** 2, dryden_psd(f, 1.0, T[i] * V, V, i > 0), rtol=1e-10)


def test_a_steady_gust_along_heading_or_down_carries_the_vehicle_with_the_air():
    """Once the airframe has settled in a constant gust it flies its trim relative to the air:
    the ground velocity changes by the gust, attitude and rates do not (lstsq: the heading is free)."""
    channels = list(CONFIG["channels"])
    flight = Flight.build()
    A, B, C, D, _ = flight_linearisation(flight, flight.trim(), record_meta_template(), channels, 1e-5)
    keep = seen_basis(A, C)
    A, B, C = keep.T @ A @ keep, keep.T @ B, C @ keep
    for gust, channel in ((0, "vn"), (2, "vd")):
        x = np.linalg.lstsq(A, -B[:, gust], rcond=None)[0]
        y = dict(zip(channels, C @ x + D[:, gust]))
        assert y[channel] == pytest.approx(1.0, abs=1e-3)
        for c in ("p", "q", "r", "phi", "theta", "ax", "ay", "az"):
            assert abs(y[c]) < 1e-3, c
