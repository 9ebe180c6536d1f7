"""The diagnosis' numbers from hold-out runs [(record, measured M, simulated Y)], M and Y N x channels.

Cost: J = mean over channels and valid samples of z = (M - Y)^2 / sigma^2, sigma the records'
noise_std (J = 1 when only noise is left, if noise_std is right). Blocks: the hold-out maneuver
segments, or fixed windows as long as the residuals stay correlated, resampled by the bootstrap so
that coloured residuals do not make every difference significant. Noise floor: the white part of
the residuals measured from the data (half the mean square of successive differences), so that the
test of a remaining gap does not trust noise_std, which is only a prior.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .settings import CONFIG


@dataclass(frozen=True)
class Block:
    """One resampling block and one 'where' segment: rows [mask] of hold-out record k."""
    record: int
    name: str
    t_start: float
    t_end: float
    mask: np.ndarray


def z2(runs, channels) -> list[np.ndarray]:
    """Per record: noise-normalised squared residuals (N x C, NaN where missing)."""
    return [((M - Y) / _sigma(rec, channels)) ** 2 for rec, M, Y in runs]


def _sigma(rec, channels) -> np.ndarray:
    return np.array([rec.noise_std[c] for c in channels], float)


def cost(z) -> float:
    return float(np.nanmean(np.concatenate([x.ravel() for x in z])))


def channel_costs(z) -> np.ndarray:
    """Mean z per channel over all records."""
    return np.nanmean(np.vstack(z), axis=0)


def _filled(e):
    """A residual with its missing samples (video dropouts, 25 Hz rows) filled linearly, for spectra."""
    ok = ~np.isnan(e)
    idx = np.arange(len(e))
    return np.interp(idx, idx[ok], e[ok])


def decorrelation_s(runs, channels) -> float:
    """How long the normalised residuals stay correlated: the first lag at which their
    autocorrelation, averaged over channels by energy, falls below 1/e."""
    covs, dt = [], None
    for rec, M, Y in runs:
        dt = 1.0 / float(rec.rate_hz)
        E = (M - Y) / _sigma(rec, channels)
        for j in range(E.shape[1]):
            if np.isfinite(E[:, j]).sum() < 16:
                continue
            e = _filled(E[:, j])
            e = e - e.mean()
            covs.append(np.fft.irfft(np.abs(np.fft.rfft(e, 2 * len(e))) ** 2)[:len(e)])   # autocovariance
    if not covs:
        return 0.0
    n = min(len(a) for a in covs)
    acf = sum(a[:n] for a in covs)   # channels weighted by their energy
    if acf[0] <= 0:
        return 0.0
    below = np.nonzero(acf / acf[0] < np.exp(-1.0))[0]
    return float((below[0] if below.size else len(acf)) * dt)


def blocks(runs, channels) -> list[Block]:
    """The maneuver segments of records that list them; elsewhere fixed windows of
    factor x the decorrelation time, within [min_s, record length / min_blocks]."""
    cfg = CONFIG["blocks"]
    out, length = [], None
    for k, (rec, _, _) in enumerate(runs):
        t = rec.t - rec.t[0]
        if rec.maneuvers:
            out += [Block(k, m.name, m.t_start, m.t_end, (t >= m.t_start) & (t < m.t_end)) for m in rec.maneuvers]
            continue
        if length is None:
            length = cfg["factor"] * decorrelation_s(runs, channels)
        L = float(np.clip(length, cfg["min_s"], max(t[-1] / cfg["min_blocks"], cfg["min_s"])))
        n = max(1, int(round(L * float(rec.rate_hz))))
        edges = list(range(0, len(t), n))
        if len(edges) > 1 and len(t) - edges[-1] < n // 2:   # a short tail joins the block before
            edges.pop()
        edges.append(len(t))
        for a, b in zip(edges[:-1], edges[1:]):
            mask = np.zeros(len(t), bool)
            mask[a:b] = True
            end = float(t[a] + (b - a) / float(rec.rate_hz))
            out.append(Block(k, f"{t[a]:.0f}-{end:.0f} s", float(t[a]), end, mask))
    return out


def _resampled(blks, num, den, rng):
    """Bootstrap draws of sum(num) / sum(den) over blocks drawn with replacement."""
    cfg = CONFIG["significance"]
    picks = rng.integers(0, len(blks), size=(cfg["bootstrap"], len(blks)))
    return num[picks].sum(axis=1) / np.maximum(den[picks].sum(axis=1), 1e-300)


def improvement_lower(blks, z_before, z_after, rng) -> float:
    """Lower quantile of the mean hold-out cost improvement per sample, blocks resampled."""
    num = np.array([np.nansum(z_before[b.record][b.mask]) - np.nansum(z_after[b.record][b.mask]) for b in blks])
    den = np.array([np.isfinite(z_before[b.record][b.mask]).sum() for b in blks], float)
    return float(np.quantile(_resampled(blks, num, den, rng), CONFIG["significance"]["quantile"]))


def noise_floor(runs, channels) -> list[np.ndarray]:
    """Per record: each channel's white-noise level in units of noise_std^2, from the data: half
    the mean square of successive differences of the normalised residual over its valid samples
    (a slow misfit hardly changes from one sample to the next; the noise does)."""
    out = []
    for rec, M, Y in runs:
        E = (M - Y) / _sigma(rec, channels)
        f = np.full(E.shape[1], np.nan)
        for j in range(E.shape[1]):
            e = E[np.isfinite(E[:, j]), j]
            if len(e) > 8:
                f[j] = 0.5 * np.mean(np.diff(e) ** 2)
        out.append(f)
    return out


def floor_z(z, floors) -> list[np.ndarray]:
    """The floor as an array shaped like z (NaN where z is missing)."""
    return [np.where(np.isfinite(zz), f[None, :], np.nan) for zz, f in zip(z, floors)]


def remaining_gap(blks, z, floors, rng, reference=None) -> dict:
    """Is the hold-out cost still above the noise floor? ratio = sum z / sum floor (1 = noise only),
    its bootstrap lower quantile, and the channels' own ratios. With `reference`, a function giving
    the ratios of flights the model makes itself (turbulence.gap_reference: a filter's innovations
    are not at the floor even when its model is right), called only when the gap is otherwise
    significant, a gap remains only above all of them as well."""
    fz = floor_z(z, floors)
    num = np.array([np.nansum(z[b.record][b.mask]) for b in blks])
    den = np.array([np.nansum(fz[b.record][b.mask]) for b in blks])
    ratio = float(num.sum() / den.sum())
    lower = float(np.quantile(_resampled(blks, num, den, rng), CONFIG["significance"]["quantile"]))
    per = channel_costs(z) / np.nanmean(np.vstack(fz), axis=0)
    tol = CONFIG["unexplained"]["max_excess"]
    significant = bool(ratio - 1.0 > tol and lower > 1.0)
    out = {"cost": cost(z), "noise_floor": cost(fz), "ratio": ratio, "ratio_lower": lower, "channel_ratio": per}
    if reference is not None and significant:
        ref = np.asarray(reference(), float)
        out["reference_ratios"] = [float(r) for r in ref]
        significant = ref.size == 0 or ratio > float(ref.max())
    return out | {"significant": significant}


def where(runs, z, blks, channels) -> dict:
    """Shares of the misfit sum(z) by channel, by block (maneuver segment or window) and by band."""
    total = sum(np.nansum(x) for x in z)
    ch = [{"name": c, "share": float(sum(np.nansum(x[:, j]) for x in z) / total)} for j, c in enumerate(channels)]
    segs = [{"name": b.name, "t_start": b.t_start, "t_end": b.t_end, "record": str(runs[b.record][0].name),
             "share": float(np.nansum(z[b.record][b.mask]) / total)} for b in blks]
    s = sum(x["share"] for x in segs) or 1.0
    for x in segs:
        x["share"] /= s   # samples outside every segment are left out
    bands_hz = CONFIG["bands_hz"]
    energy = np.zeros(len(bands_hz))
    for rec, M, Y in runs:
        E = (M - Y) / _sigma(rec, channels)
        for j in range(E.shape[1]):
            if np.isfinite(E[:, j]).sum() < 16:
                continue
            e = _filled(E[:, j])
            spec = np.abs(np.fft.rfft(e - e.mean())) ** 2
            f = np.fft.rfftfreq(len(e), 1.0 / float(rec.rate_hz))
            for b, (lo, hi) in enumerate(bands_hz):
                energy[b] += spec[(f >= lo) & (f < hi)].sum()
    energy /= energy.sum() or 1.0
    bands = [{"f_lo_hz": lo, "f_hi_hz": hi, "share": float(x)} for (lo, hi), x in zip(bands_hz, energy)]
    key = lambda d: -d["share"]
    return {"channels": sorted(ch, key=key), "segments": sorted(segs, key=key), "bands": sorted(bands, key=key)}


def _lagged(x: np.ndarray, lags) -> list[np.ndarray]:
    """The columns of x (N x k) delayed by each lag in samples, zero before the start."""
    n = len(x)
    return [np.vstack([np.zeros((min(k, n), x.shape[1])), x[:n - k]]) for k in lags]


def _input_regressors(rec, Y, lags) -> np.ndarray:
    """[1, lagged asymmetric, rectified asymmetric and symmetric strokes]: what a deterministic
    response to the inputs (a model-structure error in the dynamics) or an offset that repeats
    from record to record is made of. The rectified stroke carries what a turn either way does
    alike (extra drag and sink grow with the twist squared)."""
    dl, dr = rec.channel("delta_l"), rec.channel("delta_r")
    u = np.column_stack([dr - dl, np.abs(dr - dl), 0.5 * (dl + dr)])
    return np.column_stack([np.ones(len(u))] + _lagged(u - u[0], lags["input"]))


def _motion_regressors(rec, Y, lags) -> np.ndarray:
    """[1, the simulated outputs and their squares, lagged a little]: a misfit that is a function
    of the motion rather than of the strokes (a drag on the twist rate, a force on the relative
    pose), which the lagged strokes reach only through the model's nonlinear dynamics. The
    simulated outputs are the model's, a deterministic function of the strokes: gusts do not
    correlate with them."""
    y = Y - np.nanmean(Y, axis=0)
    y = np.nan_to_num(y / np.where(np.nanstd(y, axis=0) > 0, np.nanstd(y, axis=0), 1.0))
    return np.column_stack([np.ones(len(y))] + _lagged(np.hstack([y, y ** 2]), lags["motion"]))


def _predicted_share(regressors, lags, train_runs, holdout_runs, channels, floors) -> dict:
    """The hold-out residual's excess over its noise floor that a linear model in the regressors,
    fitted on the training residuals, predicts: (sum e^2 - sum (e - e_hat)^2) / (sum e^2 - sum
    floor) over noise-normalised residuals, per channel (below 0: the fit does not carry over) and
    over all (channels below 0 count as 0)."""
    ridge_rel = CONFIG["residual_character"]["ridge"]
    X_train = [regressors(rec, Y, lags) for rec, _, Y in train_runs]
    X_hold = [regressors(rec, Y, lags) for rec, _, Y in holdout_runs]
    E_train = [(M - Y) / _sigma(rec, channels) for rec, M, Y in train_runs]
    gram = {}   # by the training samples' validity: channels sampled alike share X^T X
    per, num, den = {}, 0.0, 0.0
    for j, c in enumerate(channels):
        ok = [np.isfinite(E[:, j]) for E in E_train]
        key = b"".join(np.packbits(o).tobytes() for o in ok)
        if key not in gram:
            X = np.vstack([R[o] for R, o in zip(X_train, ok)])
            A = X.T @ X
            gram[key] = A + ridge_rel * np.trace(A) / A.shape[0] * np.eye(A.shape[0])
        rhs = sum(R[o].T @ E[o, j] for R, E, o in zip(X_train, E_train, ok))
        beta = np.linalg.solve(gram[key], rhs)
        gain = excess = 0.0
        for (rec, M, Y), R, f in zip(holdout_runs, X_hold, floors):
            e = (M[:, j] - Y[:, j]) / rec.noise_std[c]
            ok = np.isfinite(e)
            r = e[ok] - R[ok] @ beta
            gain += float(e[ok] @ e[ok] - r @ r)
            excess += float(e[ok] @ e[ok] - ok.sum() * f[j])
        per[c] = gain / excess if excess > 0 else 0.0
        # A channel the fit predicts worse than nothing has no repeatable part (its coloured
        # residual does not repeat): it adds its excess, not a negative gain.
        num, den = num + max(gain, 0.0), den + max(excess, 0.0)
    return {"share": num / den if den > 0 else 0.0, "channels": per}


def input_driven_share(train_runs, holdout_runs, channels) -> dict:
    """How much of the hold-out residual's excess over its noise floor repeats from the training
    flight: the larger of what a response to the lagged strokes and what a function of the
    simulated motion predict (_predicted_share; `by` has both). About 0 for process noise and for
    noise, whatever their intensity; large for a deterministic misfit in the dynamics."""
    cfg = CONFIG["residual_character"]
    rate = float(holdout_runs[0][0].rate_hz)
    lags = {"input": np.arange(0, int(cfg["max_lag_s"] * rate) + 1, max(1, int(cfg["lag_step_s"] * rate))),
            "motion": [int(round(s * rate)) for s in cfg["motion_lags_s"]]}
    floors = noise_floor(holdout_runs, channels)
    by = {name: _predicted_share(f, lags, train_runs, holdout_runs, channels, floors)
          for name, f in (("inputs", _input_regressors), ("motion", _motion_regressors))}
    best = max(by.values(), key=lambda d: d["share"])
    return {"share": float(best["share"]), "channels": best["channels"],
            "by": {name: float(d["share"]) for name, d in by.items()}}


def residual_character(runs, channels) -> dict:
    """Whiteness and input correlation of the hold-out residuals per channel:
    correlated with the inputs -> unmodelled dynamics; white -> noise; slow -> bias or wind."""
    out = {}
    for j, c in enumerate(channels):
        es, ua = [], []
        for rec, M, Y in runs:
            e = (M[:, j] - Y[:, j]) / rec.noise_std[c]
            da = rec.channel("delta_r") - rec.channel("delta_l")
            ok = ~np.isnan(e)
            es.append(e[ok])
            ua.append(da[ok])
        e, u = np.concatenate(es), np.concatenate(ua)
        e0 = e - e.mean()
        r1 = float(np.dot(e0[1:], e0[:-1]) / max(np.dot(e0, e0), 1e-300))
        cu = float(abs(np.corrcoef(e0, u - u.mean())[0, 1])) if np.std(u) > 0 else 0.0
        mean_share = float(e.mean() ** 2 / max(np.mean(e ** 2), 1e-300))
        kind = "noise" if abs(r1) < 0.2 else ("bias or slow drift" if mean_share > 0.5 else
                                            "input-correlated dynamics" if cu > 0.2 else "coloured")
        out[c] = {"lag1_autocorrelation": r1, "input_correlation": cu, "mean_share": mean_share, "character": kind}
    return out
