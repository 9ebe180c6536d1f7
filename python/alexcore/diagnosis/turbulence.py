"""Turbulence judged by the filter-error method, for the diagnosis (docs/diagnosis.md).

Turbulence is process noise: an output-error refit cannot follow one realisation
of it. Instead the nominal fit's residuals e = measured - simulated are modelled
as the response of the flight dynamics, linearised piecewise along each record's
own simulation, to gusts on the model's gust inputs (gust_u, gust_v, gust_w: along
heading, right, down), plus the records' sensor noise:

    x' = A x + B g,   g = Dryden shaping filters driven by unit white noise,
    e  = C x + D g + v,   v ~ N(0, noise_std^2),

A from the C++ linearisation (reduced coordinates on the constraint manifold), B,
C, D by central differences of the constrained accelerations and of the sensor
model. The gust intensities sigma_u, sigma_v, sigma_w are fitted by maximum
likelihood on the training residuals; a Kalman filter (C++) with them then
predicts the hold-out residuals one sample ahead, and its innovations take the
place of a refit's residuals.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.optimize import minimize

from .. import _core
from ..config import settings
from ..fitting.flight_fit import record_simulator
from ..mechanics.flight import GUSTS, Flight, heading_of, rotate_heading
from ..records.sensors import SENSOR_CHANNELS, meta_for_channels, sensor_config
from .statistics import floor_z, noise_floor, z2

GUST_NAMES = ("u", "v", "w")


@dataclass
class ResidualModel:
    """Discrete residual model of one record, piecewise along it: from sample starts[j] on,
    x_{k+1} = Phi[j] x_k + w_k, e_k = C[j] x_k + v_k. Q[j] and P0 hold one matrix per gust component
    at unit intensity: the process-noise covariance over one sample and the initial covariance are
    sum_i sigma_i^2 Q[j][i], sum_i sigma_i^2 P0[i]. x = [airframe; shaping filters]: the airframe
    states are basis^T [y; y'] in segment j's reduced coordinates N[j] (q (+) N y, v + N y'), and the
    gust inputs are H times the shaping-filter states (what the filter-error fit's DAE filter needs)."""
    starts: list
    Phi: list
    Q: list
    C: list
    N: list
    P0: np.ndarray
    basis: np.ndarray
    H: np.ndarray

    def process_noise(self, sigma) -> list:
        """Each segment's process-noise covariance over one sample at the gust intensities sigma."""
        s2 = np.asarray(sigma, float) ** 2
        return [np.tensordot(s2, Q, 1) for Q in self.Q]

    def initial_covariance(self, sigma) -> np.ndarray:
        return np.tensordot(np.asarray(sigma, float) ** 2, self.P0, 1)

    def innovations(self, sigma, E: np.ndarray, R: np.ndarray) -> dict:
        """The Kalman filter over the residuals E (N x channels, NaN = missing) with noise variances R."""
        return _core.linear_filter_innovations(self.starts, self.Phi, self.process_noise(sigma), self.C, R, E,
                                               np.zeros(len(self.Phi[0])), self.initial_covariance(sigma))


@dataclass
class GustFilter:
    """The turbulence step's filter: the gust intensities fitted on the training records and each
    hold-out record's residual model with its noise variances, so that the hold-out residuals of
    the candidates judged after turbulence are filtered as the step's own were."""
    sigma: np.ndarray
    models: list   # (ResidualModel, R) per hold-out record
    channels: list

    def innovations(self, k: int, rec, M, Y, psi=None) -> tuple[dict, np.ndarray]:
        """Hold-out record k's filter output and its innovations in north/east axes, vn and ve turned
        by the heading psi (default: the record's)."""
        psi = rec.channel("psi") if psi is None else psi
        model, R = self.models[k]
        f = model.innovations(self.sigma, heading_turn(psi, self.channels, M - Y), R)
        return f, heading_turn(psi, self.channels, f["innovations"], back=True)

    def runs(self, holdout_runs) -> list:
        """[(record, measured, one-step prediction)]: the residuals become the innovations."""
        return [(rec, M, M - self.innovations(k, rec, M, Y)[1]) for k, (rec, M, Y) in enumerate(holdout_runs)]


def dryden_filters(T) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dryden shaping filters at unit intensity (the spectra of cpp/src/turbulence.cpp), time
    constants T = L / V per component: s' = F s + G w (w unit white), gusts = H s. u is first-order,
    v and w are (1 + sqrt(3) T s) / (1 + T s)^2, in states scaled to a stationary variance of 1/4
    each (the covariance stays well conditioned for T of tens of seconds)."""
    F, G, H = np.zeros((5, 5)), np.zeros((5, 3)), np.zeros((3, 5))
    F[0, 0], G[0, 0], H[0, 0] = -1.0 / T[0], np.sqrt(2.0 / T[0]), 1.0
    for k in (1, 2):
        i, Tk = 2 * k - 1, T[k]
        F[i:i + 2, i:i + 2] = [[0.0, 1.0 / Tk], [-1.0 / Tk, -2.0 / Tk]]
        G[i + 1, k] = 1.0 / np.sqrt(Tk)
        H[k, i:i + 2] = [1.0, np.sqrt(3.0)]
    return F, G, H


def flight_linearisation(flight: Flight, trim, record_meta: dict, channels, step: float, sensor_effects=(),
                         near=None):
    """A, B (state x = [y; y'] of alexcore.mechanics.modes / equilibrium.hpp; the gust inputs) and C, D (the
    channels from x and from the gusts) about a trim, or any state with its strokes (q, v, delta_l,
    delta_r), and the reduced coordinates' basis N (the one nearest to `near` if given). The specific
    forces see the gusts directly (D)."""
    system, model = flight.system, flight.system.model
    p = flight.parameter_vector()
    lin = _core.linearize(system, p, flight.input_table([0.0, 1.0], [trim.delta_l] * 2, [trim.delta_r] * 2),
                          0.0, trim.q, trim.v, near if near is not None else np.zeros((0, 0)))
    A, N = lin["A"], lin["N"]
    nd = N.shape[1]
    names = list(system.input_names)
    u0 = np.zeros(len(names))
    u0[names.index("delta_l")], u0[names.index("delta_r")] = trim.delta_l, trim.delta_r
    gust = [names.index(g) for g in GUSTS]
    cfg = sensor_config(flight.description, record_meta, sensor_effects)
    data = model.create_data()
    rows = [SENSOR_CHANNELS.index(c) for c in channels]

    def respond(z):   # z = [x; gusts] -> [reduced accelerations y''; channels]
        u = u0.copy()
        u[gust] = z[2 * nd:]
        q = _core.integrate(model, trim.q, N @ z[:nd])
        v = trim.v + N @ z[nd:2 * nd]
        vdot, _ = _core.constrained_accelerations(system, p, u, 0.0, q, v)
        return np.concatenate([N.T @ vdot, _core.measure(model, data, cfg, q, v, vdot)[rows]])

    J = np.column_stack([(respond(step * e) - respond(-step * e)) / (2 * step) for e in np.eye(2 * nd + 3)])
    B = np.zeros((2 * nd, 3))
    B[nd:] = J[:nd, 2 * nd:]
    return A, B, J[nd:, :2 * nd], J[nd:, 2 * nd:], N


def seen_basis(A, C) -> np.ndarray:
    """An orthonormal basis of the states that the dynamics or the channels see: the complement of
    the null space of [A; C] (the position), which is A-invariant, so the rest evolves on its own."""
    _, s, Vt = np.linalg.svd(np.vstack([A, C]))
    return Vt[: int(np.sum(s > 1e-9 * s[0]))].T


def _discretised(A, B, C, D, keep, shaping, dt):
    """Phi, Q (one per gust component at unit intensity) and C of the airframe states keep^T x with the
    shaping filters (F, G, H) over dt, exactly (Van Loan)."""
    Fg, Gg, Hg = shaping
    A, B, C = keep.T @ A @ keep, keep.T @ B, C @ keep
    nx, n = len(A), len(A) + len(Fg)
    F = np.block([[A, B @ Hg], [np.zeros((len(Fg), nx)), Fg]])
    Q = np.zeros((3, n, n))
    for i in range(3):
        Gi = np.zeros(n)
        Gi[nx:] = Gg[:, i]
        E = scipy.linalg.expm(np.block([[-F, np.outer(Gi, Gi)], [np.zeros((n, n)), F.T]]) * dt)
        Phi = E[n:, n:].T
        Q[i] = Phi @ E[:n, n:]
    return Phi, 0.5 * (Q + Q.transpose(0, 2, 1)), np.hstack([C, D @ Hg])


def _shaping(flight: Flight, trim):
    scales = _core.dryden_scales(1.0, flight.altitude(trim))
    return dryden_filters(np.asarray(scales["length"]) / trim.airspeed)


def residual_model(flight: Flight, trim, record_meta: dict, channels, dt: float, step: float,
                   sensor_effects=()) -> ResidualModel:
    """The flight dynamics about the trim driven by Dryden gusts, seen in the channels, discretised
    exactly over dt (Van Loan), the unseen states dropped (seen_basis): one segment. Gusts start
    stationary, the airframe at trim (as the nominal simulation does)."""
    A, B, C, D, N = flight_linearisation(flight, trim, record_meta, channels, step, sensor_effects)
    keep = seen_basis(A, C)
    shaping = _shaping(flight, trim)
    Phi, Q, Cx = _discretised(A, B, C, D, keep, shaping, dt)
    n, nx = len(Phi), keep.shape[1]
    P0 = np.zeros((3, n, n))
    for i in range(3):
        P0[i, nx:, nx:] = scipy.linalg.solve_continuous_lyapunov(shaping[0], -np.outer(shaping[1][:, i],
                                                                                        shaping[1][:, i]))
    return ResidualModel([0], [Phi], [Q], [Cx], [N], P0, keep, shaping[2])


def residual_model_along(flight: Flight, trim, starts, points, record_meta: dict, channels, dt: float, step: float,
                         sensor_effects=()) -> ResidualModel:
    """The residual model piecewise along a flight: the trim's P0, seen states and gust filters,
    linearised again at each of `points` (q, v, delta_l, delta_r: states of the flight and their strokes),
    the segment from sample starts[j] on, each turned to heading 0 (the dynamics do not depend on the
    heading, vn and ve then come in heading axes), in the reduced coordinates nearest to the trim's. About
    the trim the model holds in a straight glide only (docs/estimation.md, "Turbulent records")."""
    base = residual_model(flight, trim, record_meta, channels, dt, step, sensor_effects)
    shaping = _shaping(flight, trim)
    Phi, Q, C, N = [], [], [], []
    for pt in points:
        q = rotate_heading(pt.q, -heading_of(pt.q))
        A, B, Cc, D, Nj = flight_linearisation(flight, Point(q, pt.v, pt.delta_l, pt.delta_r), record_meta, channels,
                                               step, sensor_effects, near=base.N[0])
        for lst, m in zip((Phi, Q, C), _discretised(A, B, Cc, D, base.basis, shaping, dt)):
            lst.append(m)
        N.append(Nj)
    return ResidualModel(list(starts), Phi, Q, C, N, base.P0, base.basis, base.H)


def record_residual_model(flight: Flight, record, channels, effects=(), fitted=(), theta=()) -> ResidualModel:
    """One record's residual model along its own simulation (fitting.flight_fit.record_simulator, the
    `fitted` parameters at theta), linearised every [candidates.turbulence] linearisation_interval_s."""
    cfg = settings("diagnosis")["candidates"]["turbulence"]
    sim = record_simulator(flight, record, list(fitted), channels, effects, jacobian="differences")
    sim.simulate(np.asarray(theta, float))
    tr = sim.trajectory()
    dt = 1.0 / float(record.rate_hz)
    starts = list(range(0, len(record.t), max(1, round(float(cfg["linearisation_interval_s"]) / dt))))
    dl, dr = record.channel("delta_l"), record.channel("delta_r")
    return residual_model_along(flight, flight.trim(), starts, [Point(tr.q[k], tr.v[k], dl[k], dr[k]) for k in starts],
                                meta_for_channels(record.meta, channels), channels, dt,
                                float(cfg["difference_step"]), effects)


@dataclass
class Point:
    """A state of the flight and its strokes, to linearise at."""
    q: np.ndarray
    v: np.ndarray
    delta_l: float
    delta_r: float


def heading_turn(psi, channels, E, back: bool = False) -> np.ndarray:
    """vn, ve turned into the heading axes (forward, right) by the measured heading psi, where the
    model trimmed at heading 0 gives them and the gusts act; back: from heading axes to north, east."""
    E = np.array(E, float)
    if "vn" not in channels:
        return E
    i, j = channels.index("vn"), channels.index("ve")
    c, s = np.cos(psi), np.sin(psi) * (-1.0 if back else 1.0)
    E[:, i], E[:, j] = c * E[:, i] + s * E[:, j], -s * E[:, i] + c * E[:, j]
    return E


def _record_problem(flight, rec, M, Y, channels, sensor_effects):
    """(residual model along the record's simulation, residuals in heading axes, noise variances) of one record."""
    if ("vn" in channels) != ("ve" in channels):
        raise ValueError("the filter-error turbulence judgement needs both vn and ve, or neither")
    if "vn" in channels and rec.noise_std["vn"] != rec.noise_std["ve"]:
        raise ValueError(f"{rec.source}: noise_std of vn ({rec.noise_std['vn']}) and ve ({rec.noise_std['ve']}) "
                         f"differ; turning them into heading axes needs them equal")
    R = np.array([rec.noise_std[c] ** 2 for c in channels])
    E = heading_turn(rec.channel("psi"), channels, M - Y)
    return record_residual_model(flight, rec, channels, sensor_effects), E, R


def fit_gust_intensities(problems, start: float, bounds, ftol: float, hessian_step: float):
    """Maximum-likelihood gust intensities sigma_u, v, w [m/s] (over ln sigma, within bounds) from
    the residuals of several records; their standard deviations from the curvature of the
    likelihood (inf where it is flat, e.g. at the lower bound)."""
    def nll(log_sigma):
        return sum(m.innovations(np.exp(log_sigma), E, R)["neg_log_likelihood"] for m, E, R in problems)

    lo, hi = np.log(bounds)
    res = minimize(nll, np.full(3, np.log(start)), method="L-BFGS-B", bounds=[(lo, hi)] * 3, options={"ftol": ftol})
    H = _hessian(nll, res.x, res.fun, hessian_step)
    try:
        np.linalg.cholesky(H)
        std_log = np.sqrt(np.diag(np.linalg.inv(H)))
    except np.linalg.LinAlgError:
        std_log = np.full(3, np.inf)
    sigma = np.exp(res.x)
    return sigma, sigma * std_log, res


def _hessian(f, x, fx, h):
    """Central second differences of f at x (fx = f(x))."""
    n = len(x)
    H = np.zeros((n, n))
    e = h * np.eye(n)
    for a in range(n):
        H[a, a] = (f(x + e[a]) - 2 * fx + f(x - e[a])) / (h * h)
        for b in range(a):
            H[a, b] = H[b, a] = (f(x + e[a] + e[b]) - f(x + e[a] - e[b]) - f(x - e[a] + e[b])
                                 + f(x - e[a] - e[b])) / (4 * h * h)
    return H


def replicate_measurements(flight: Flight, sensor_effects, sigma, records, read, gust_step: float,
                           rng) -> list | None:
    """One replicate of gap_reference: each record flown again by the model with fresh Dryden gusts
    at the intensities sigma (drawn every gust_step seconds and interpolated linearly: the
    integrator stops at every kink of the inputs), the records' noise_std added where the record
    has samples; the measured channels `read` per record, or None when the gusts make a flight
    diverge."""
    trim = flight.trim()
    unit = np.asarray(_core.dryden_scales(10.0, flight.altitude(trim))["sigma"], float)   # sigma_w = 1 m/s
    out = []
    try:
        for rec in records:
            t = rec.t - rec.t[0]
            g = _core.turbulence_series(10.0, flight.altitude(trim), trim.airspeed, gust_step,
                                        float(t[-1]) + gust_step, int(rng.integers(2 ** 63))) / unit * sigma
            tg = gust_step * np.arange(len(g))
            g = np.column_stack([np.interp(t, tg, g[:, i]) for i in range(3)])
            Y = record_simulator(flight, rec, [], read, sensor_effects, gusts=g).simulate(np.zeros(0))
            M = Y + rng.standard_normal(Y.shape) * np.array([rec.noise_std.get(c, 0.0) for c in read])
            M[np.isnan(np.column_stack([rec.channel(c) for c in read]))] = np.nan
            out.append(M)
    except (RuntimeError, ValueError):
        return None
    return out


def gap_reference(flight: Flight, sensor_effects, gusts: GustFilter, records, n: int, seed: int,
                  replicates) -> np.ndarray:
    """The remaining-gap ratios (statistics.remaining_gap: the filter's noise-normalised innovations
    over their own white part) of flights the model makes itself: n replicates of all hold-out
    records (replicate_measurements, one random stream each from `seed`; those that fly), each
    residual against the model's gust-free flight put through the same filter. The filter is linear
    about the gust-free flight, so its innovations are not white where the gusts carry the flight
    out of the linear range (strong gusts, the heading's drift): a measured ratio inside these is
    what the model leaves. replicates(streams, read): the replicates' measurements, one list per
    stream (the diagnosis deals them out over its workers, candidates.gap_replicate)
    (docs/diagnosis.md)."""
    channels = list(gusts.channels)
    read = channels + ([] if "psi" in channels else ["psi"])
    streams = np.random.SeedSequence(seed).spawn(n)
    nominal = [record_simulator(flight, rec, [], read, sensor_effects).simulate(np.zeros(0)) for rec in records]
    j = [read.index(c) for c in channels]
    ratios = []
    for measured in replicates(streams, read):
        if measured is None:   # a flight the gusts make diverge: no replicate
            continue
        runs = []
        for k, (rec, M, Y0) in enumerate(zip(records, measured, nominal)):
            _, nu = gusts.innovations(k, rec, M[:, j], Y0[:, j], psi=M[:, read.index("psi")])
            runs.append((rec, nu, np.zeros_like(nu)))
        z = z2(runs, channels)
        ratios.append(sum(map(np.nansum, z)) / sum(map(np.nansum, floor_z(z, noise_floor(runs, channels)))))
    return np.array(ratios)


def _whiteness(rec, series, channels, max_lag) -> list:
    """Ljung-Box Q of each channel at its own sample rate (25 Hz video channels every other row)."""
    out = []
    rates = rec.meta.get("channel_rate_hz", {})
    for j, c in enumerate(channels):
        k = max(1, round(float(rec.rate_hz) / float(rates.get(c, rec.rate_hz))))
        first = int(np.argmax(np.isfinite(series[:, j])))
        x = series[first::k, j]
        out.append(_core.channel_statistics(x, x, x, max_lag).ljung_box)
    return out


def judge_turbulence(flight: Flight, sensor_effects, train_runs, holdout_runs, channels,
                     config: dict) -> tuple[list, dict, GustFilter]:
    """The filter-error judgement along the records' flights by the model so far (its fitted parameters and
    effects; sensor_effects with their values): gust intensities fitted on the training residuals, the hold-out
    residuals filtered with them. Returns the hold-out runs [(record, measured, one-step prediction)]
    (their residuals are the innovations, in north/east again), what the candidate reports:
    params, normalised innovation squared (NIS: innovations over their predicted variance; ~1 when
    the gust model accounts for the misfit), whiteness of innovations against residuals; and the
    filter, for the candidates judged after it."""
    channels = list(channels)
    train = [_record_problem(flight, rec, M, Y, channels, sensor_effects) for rec, M, Y in train_runs]
    sigma, std, res = fit_gust_intensities(train, float(config["sigma_start_ms"]), config["sigma_bounds_ms"],
                                           float(config["ftol"]), float(config["hessian_step"]))
    problems = [_record_problem(flight, rec, M, Y, channels, sensor_effects) for rec, M, Y in holdout_runs]
    gusts = GustFilter(sigma, [(model, R) for model, _, R in problems], channels)
    runs, nis, q_res, q_inn = [], [], np.zeros(len(channels)), np.zeros(len(channels))
    for k, (rec, M, Y) in enumerate(holdout_runs):
        f, nu = gusts.innovations(k, rec, M, Y)
        nis.append(f["innovations"] ** 2 / f["innovation_variance"])
        runs.append((rec, M, M - nu))
        q_res += _whiteness(rec, M - Y, channels, int(config["max_lag"]))
        q_inn += _whiteness(rec, nu, channels, int(config["max_lag"]))
    nis = np.vstack(nis)
    info = {
        "params": {f"sigma_{g}_ms": {"value": float(s), "std": float(d)} for g, s, d in zip(GUST_NAMES, sigma, std)},
        "normalised_innovation_squared": float(np.nanmean(nis)),
        "channel_nis": {c: float(np.nanmean(nis[:, j])) for j, c in enumerate(channels)},
        "whiteness": {"ljung_box_residual": dict(zip(channels, map(float, q_res))),
                      "ljung_box_innovation": dict(zip(channels, map(float, q_inn))),
                      "ratio": float(q_inn.sum() / q_res.sum())},
        "train_neg_log_likelihood": float(res.fun), "likelihood_evaluations": int(res.nfev),
    }
    return runs, info, gusts
