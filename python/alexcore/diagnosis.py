"""Sim-to-real gap diagnosis: where the hold-out misfit lies (channel,
maneuver segment, frequency band), which candidate effect of the effect
library explains it (each refitted on the training records and judged on the
hold-out records only; turbulence, process noise, by the filter-error method of
turbulence_filter.py instead), and how far it shrinks. Never reads .truth.json.

Cost: the noise-normalised hold-out cost J = mean over channels and samples
of (measured - simulated)^2 / sigma^2, sigma the records' stated noise_std
(J = 1 for a model that leaves only the noise). shrink = 1 - J_with / J_base.
Significance: shrink >= min_shrink and a block bootstrap over the hold-out
maneuver segments whose lower quantile of the improvement stays above 0, so
coloured residuals (a segment is one block) do not make every candidate
significant and the added parameters pay on data they were not fitted to.
"""
from __future__ import annotations

import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager

import numpy as np

from .fitting import fit_records, simulate_records, _records
from .flight import Flight, MEASUREMENT_EFFECTS
from .model import DATA_DIR
from .turbulence_filter import judge_turbulence

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

CONFIG = tomllib.loads((DATA_DIR / "diagnosis.toml").read_text())
ALL_EFFECTS = list(CONFIG["candidates"])


def _say(msg):
    print(f"[diagnose] {msg}", file=sys.stderr, flush=True)


def _z2(runs, channels):
    """Per record: noise-normalised squared residuals (N x C, NaN where missing)."""
    out = []
    for rec, M, Y in runs:
        sigma = np.array([rec.noise_std.get(c, np.nan) for c in channels])
        if np.isnan(sigma).any() or (sigma <= 0).any():
            bad = [c for c, s in zip(channels, sigma) if not s > 0]
            raise ValueError(f"{rec.source}: noise_std has no positive value for {', '.join(bad)}")
        out.append(((M - Y) / sigma) ** 2)
    return out


def _cost(z2s) -> float:
    allz = np.concatenate([z.ravel() for z in z2s])
    return float(np.nanmean(allz))


def _segments(runs):
    """(record index, name, t_start, t_end, row mask) of every maneuver segment."""
    segs = []
    for k, (rec, _, _) in enumerate(runs):
        t = rec.t - rec.t[0]
        for m in rec.maneuvers:
            segs.append((k, m.name, m.t_start, m.t_end, (t >= m.t_start) & (t < m.t_end)))
        if not rec.maneuvers:
            segs.append((k, "whole record", float(t[0]), float(t[-1]), np.ones(len(t), bool)))
    return segs


def _where(runs, z2s, channels, rate_hz):
    total = sum(np.nansum(z) for z in z2s)
    ch = [{"name": c, "share": float(sum(np.nansum(z[:, j]) for z in z2s) / total)} for j, c in enumerate(channels)]
    segs = []
    for k, name, t0, t1, mask in _segments(runs):
        segs.append({"name": name, "t_start": float(t0), "t_end": float(t1), "record": str(runs[k][0].name),
                     "share": float(np.nansum(z2s[k][mask]) / total)})
    s = sum(x["share"] for x in segs) or 1.0
    for x in segs:
        x["share"] /= s   # samples outside every segment are left out
    energy = np.zeros(len(CONFIG["bands_hz"]))
    for (rec, M, Y) in runs:
        for j, c in enumerate(channels):
            e = (M[:, j] - Y[:, j]) / rec.noise_std[c]
            ok = ~np.isnan(e)
            if ok.sum() < 16:
                continue
            idx = np.arange(len(e))
            e = np.interp(idx, idx[ok], e[ok])           # video dropouts and 25 Hz rows filled for the spectrum
            spec = np.abs(np.fft.rfft(e - e.mean())) ** 2
            f = np.fft.rfftfreq(len(e), 1.0 / rate_hz)
            for b, (lo, hi) in enumerate(CONFIG["bands_hz"]):
                energy[b] += spec[(f >= lo) & (f < hi)].sum()
    energy /= energy.sum() or 1.0
    bands = [{"f_lo_hz": lo, "f_hi_hz": hi, "share": float(x)} for (lo, hi), x in zip(CONFIG["bands_hz"], energy)]
    key = lambda d: -d["share"]
    return {"channels": sorted(ch, key=key), "segments": sorted(segs, key=key), "bands": sorted(bands, key=key)}


def _residual_character(runs, channels):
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


def _bootstrap_lower(runs, z_base, z_cand, rng, n, q):
    """Lower quantile of the hold-out cost improvement, resampling maneuver segments as blocks."""
    segs = _segments(runs)
    d = np.array([np.nansum(z_base[k][m]) - np.nansum(z_cand[k][m]) for k, _, _, _, m in segs])
    w = np.array([np.isfinite(z_base[k][m]).sum() for k, _, _, _, m in segs])
    picks = rng.integers(0, len(segs), size=(n, len(segs)))
    stats = d[picks].sum(axis=1) / np.maximum(w[picks].sum(axis=1), 1)
    return float(np.quantile(stats, q))


def _turbulence_candidate(fitted, train_runs, base_runs, z_base, channels, say):
    """Turbulence by the filter-error method (turbulence_filter.py): the hold-out innovations take the
    place of a refit's residuals in the cost and the bootstrap; significant only if they also have
    the size the filter predicts (process noise absorbs much of any model error, not consistently)."""
    t0 = time.perf_counter()
    sig, tcfg = CONFIG["significance"], CONFIG["candidates"]["turbulence"]
    rng = np.random.default_rng([sig["seed"], ALL_EFFECTS.index("turbulence")])
    try:
        runs, info = judge_turbulence(fitted, train_runs, base_runs, channels, tcfg)
    except (RuntimeError, ValueError) as e:
        say(f"turbulence: filter error failed ({e}); not significant")
        return {"effect": "turbulence", "holdout_cost": None, "shrink": 0.0, "significant": False, "params": {},
                "error": str(e)}, base_runs
    z = _z2(runs, channels)
    J = _cost(z)
    shrink = 1.0 - J / _cost(z_base)
    lower = _bootstrap_lower(base_runs, z_base, z, rng, sig["bootstrap"], sig["quantile"])
    consistent = info["normalised_innovation_squared"] <= tcfg["max_nis"]
    significant = bool(shrink >= sig["min_shrink"] and lower > 0.0 and consistent)
    say(f"turbulence: hold-out cost {J:.4f}, shrink {shrink:+.3f}, normalised innovation squared "
        f"{info['normalised_innovation_squared']:.2f}, {'significant' if significant else 'not significant'} "
        f"({time.perf_counter() - t0:.1f} s)")
    return {"effect": "turbulence", "holdout_cost": J, "shrink": shrink, "significant": significant,
            "bootstrap_lower": lower, "consistent": bool(consistent),
            "method": "filter error: Dryden gusts through the flight dynamics linearised about trim, intensities "
                      "by maximum likelihood on the training residuals, hold-out one-step innovations",
            **info}, runs


def _refit(name, train, holdout, start_values, config, n_threads):
    """One candidate: its effect switched on, its parameters and the nominal ones refitted on the
    training records, then the hold-out records flown. Runs in a worker process (local pool or
    Dask), hence top level with picklable arguments (Records pickle)."""
    t0 = time.perf_counter()
    cand = config["candidates"][name]
    channels = list(config["channels"])
    effect = [{"name": name, "params": {}}]
    fit = fit_records(train, params=list(config["nominal_parameters"]) + list(cand["params"]), channels=channels,
                      effects=effect, start={**start_values, **cand.get("fixed", {}), **cand["params"]},
                      bounds={k: tuple(v) for k, v in cand.get("bounds", {}).items()},
                      max_iterations=config["max_iterations"], progress=False, noise="record", n_threads=n_threads)
    flight = Flight.build(effects=[e for e in effect if name not in MEASUREMENT_EFFECTS], params=cand.get("fixed", {}))
    runs = simulate_records(flight, holdout, fit.fitted_values, channels, effect)
    return {"fitted": fit.fitted_values, "std": {n: p.std for n, p in fit.result.parameters.items()},
            "simulated": [Y for _, _, Y in runs], "wall_s": time.perf_counter() - t0}


@contextmanager
def _executor(scheduler, max_workers, n_tasks):
    """(a concurrent.futures executor, how many tasks it runs at once): the Dask cluster at the
    scheduler address, or a local pool of spawned processes (a child forked from a process that
    ran the C++ core's threads can deadlock)."""
    if scheduler:
        from dask.distributed import Client
        with Client(scheduler) as client:
            yield client.get_executor(), max(1, min(sum(client.nthreads().values()), n_tasks))
    else:
        n = max(1, min(max_workers or os.cpu_count() or 1, n_tasks))
        with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn")) as pool:
            yield pool, n


def _baseline_report(base, base_runs, z_base, train_runs, channels, rate):
    """The baseline's costs and parameters, and where its hold-out misfit lies."""
    return {
        "baseline": {
            "holdout_cost": _cost(z_base),
            "train_cost": _cost(_z2(train_runs, channels)),
            "channel_rms": {c: float(np.sqrt(np.nanmean(np.concatenate([(M - Y)[:, j] ** 2 for _, M, Y in base_runs]))))
                            for j, c in enumerate(channels)},
            "parameters": {n: {"value": e.value, "std": e.std} for n, e in base.result.parameters.items()}},
        "where": _where(base_runs, z_base, channels, rate),
        "residuals": _residual_character(base_runs, channels),
    }


def _judge(name, out, base, base_runs, z_base, J_base, channels):
    """The candidate's report entry and hold-out runs from a worker's refit."""
    sig = CONFIG["significance"]
    runs = [(rec, M, Y) for (rec, M, _), Y in zip(base_runs, out["simulated"])]
    z = _z2(runs, channels)
    J = _cost(z)
    shrink = 1.0 - J / J_base
    rng = np.random.default_rng([sig["seed"], ALL_EFFECTS.index(name)])   # the same draws in any completion order
    lower = _bootstrap_lower(base_runs, z_base, z, rng, sig["bootstrap"], sig["quantile"])
    fitted = out["fitted"]
    entry = {
        "effect": name, "holdout_cost": J, "shrink": shrink,
        "significant": bool(shrink >= sig["min_shrink"] and lower > 0.0), "bootstrap_lower": lower,
        "params": {k.split(".", 1)[1]: {"value": fitted[k], "std": out["std"][k]}
                   for k in CONFIG["candidates"][name]["params"]},
        "masking_sigma": {n: (fitted[n] - base.fitted_values[n]) / max(base.result.parameters[n].std, 1e-300)
                          for n in CONFIG["nominal_parameters"]},
        "channel_shrink": {c: float(1.0 - np.nanmean(np.concatenate([zz[:, j] for zz in z]))
                                    / np.nanmean(np.concatenate([zz[:, j] for zz in z_base])))
                           for j, c in enumerate(channels)},
        "wall_s": out["wall_s"]}
    return entry, runs


def diagnose(train, holdout, effects=None, progress=True, scheduler=None, max_workers=None) -> dict:
    """Diagnose the gap between the model and the records (paths, stems or Records).
    The candidate refits run in parallel: on the Dask cluster at the scheduler address, or in a
    local pool of max_workers processes (None: one per core)."""
    say = _say if progress else (lambda m: None)
    t_start = time.perf_counter()
    channels = list(CONFIG["channels"])
    nominal = list(CONFIG["nominal_parameters"])
    effects = ALL_EFFECTS if effects is None else list(effects)
    for e in effects:
        if e not in CONFIG["candidates"]:
            raise ValueError(f"unknown candidate effect '{e}' (known: {', '.join(ALL_EFFECTS)})")
    refits = [e for e in effects if e != "turbulence"]
    train, holdout = _records(train), _records(holdout)
    rate = float(holdout[0].rate_hz)
    say(f"baseline: fitting {', '.join(nominal)} to {len(train)} training record(s)")
    base = fit_records(train, params=nominal, channels=channels, max_iterations=CONFIG["max_iterations"],
                       progress=False, noise="record")
    base_runs = simulate_records(Flight.build(), holdout, base.fitted_values, channels)
    z_base = _z2(base_runs, channels)
    J_base = _cost(z_base)
    say(f"baseline hold-out cost {J_base:.4f} (1 = noise only)")
    done, runs = {}, {}   # by candidate, in completion order
    with _executor(scheduler, max_workers, len(refits)) as (pool, n_parallel):
        # One finite-difference thread per fit when the fits themselves share the cores.
        n_threads = 1 if n_parallel > 1 else None
        futures = {pool.submit(_refit, name, train, holdout, base.fitted_values, CONFIG, n_threads): name
                   for name in refits}
        say(f"{len(refits)} candidate refit(s), {n_parallel} at a time "
            f"({'Dask at ' + scheduler if scheduler else 'local processes'})")
        try:
            train_runs = simulate_records(Flight.build(), train, base.fitted_values, channels)   # while the workers fit
            report = _baseline_report(base, base_runs, z_base, train_runs, channels, rate)
            if "turbulence" in effects:   # the filter error runs here while the workers refit
                turbulence = _turbulence_candidate(base.fitted_values, train_runs, base_runs, z_base, channels, say)
            for fut in as_completed(futures):
                name = futures[fut]
                try:
                    out = fut.result()
                except Exception as e:   # a failed fit, a lost worker or process: this candidate only
                    say(f"{name}: refit failed ({e}); not significant")
                    done[name] = {"effect": name, "holdout_cost": None, "shrink": 0.0, "significant": False,
                                  "params": {}, "error": str(e)}
                    continue
                entry, runs[name] = _judge(name, out, base, base_runs, z_base, J_base, channels)
                done[name] = entry
                say(f"{name}: hold-out cost {entry['holdout_cost']:.4f}, shrink {entry['shrink']:+.3f}, "
                    f"{'significant' if entry['significant'] else 'not significant'} ({entry['wall_s']:.1f} s)")
        finally:
            for fut in futures:   # on an error here, do not wait for the refits not yet started
                fut.cancel()
    report["candidates"] = [done[name] for name in refits]   # the request's order, not the completion order
    series = {"baseline": base_runs, **{n: runs[n] for n in refits if n in runs}}
    if "turbulence" in effects:
        entry, series["turbulence"] = turbulence
        report["candidates"].append(entry)
    best = max((c for c in report["candidates"] if c["significant"]), key=lambda c: c["shrink"], default=None)
    report["candidates"].sort(key=lambda c: (not c["significant"], -(c["shrink"] or 0.0)))
    report["verdict"] = {"effect": best["effect"], "shrink": best["shrink"]} if best else {"effect": None, "shrink": 0.0}
    report["wall_s"] = time.perf_counter() - t_start
    report["_series"] = series
    say(f"verdict: {report['verdict']['effect']} ({report['wall_s']:.0f} s)")
    return report
