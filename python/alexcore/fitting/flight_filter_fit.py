"""Filter-error fits of the flying ALEX to turbulent records (docs/estimation.md, "Turbulent
records"): the parameters by maximum likelihood of an extended Kalman filter whose prediction is
the DAE itself (C++ FlightFilterSimulator), with process noise on the gust inputs.

1. An output-error fit: the start, and residuals to size the gusts on.
2. The gust intensities by maximum likelihood on those residuals, through the diagnosis' gust
   model (the flight linearised along each record's simulation at the start, Dryden gusts;
   diagnosis/turbulence.py).
3. The filter's gains from the same model at those intensities, once; the parameters by the
   output-error estimator on the filter's whitened innovations (their Jacobian by differences over
   simulator clones), which at fixed gains is the filter-error likelihood.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .. import _core
from ..config import settings
from ..diagnosis.turbulence import GUST_NAMES, ResidualModel, _record_problem, fit_gust_intensities
from ..mechanics.effects import parse_effects
from ..mechanics.flight import GUSTS, Flight
from ..parallel import available_cores
from ..progress import say
from ..records.record import check_distinct
from .estimation import _result
from .flight_fit import (SENSOR_PARAMETERS, FlightFit, _Outputs, _progress, _records, estimator_options, fit_records,
                         holdout_statistics, record_simulator, simulate_records)


def record_filter(flight: Flight, record, fitted: list[str], channels: list[str], sigma, model: ResidualModel,
                  effects=()):
    """The C++ filter of one record: its deterministic simulator (record_simulator) and its gust model
    (diagnosis.turbulence.record_residual_model) at intensities sigma."""
    sim = record_simulator(flight, record, fitted, channels, effects, jacobian="differences")
    names = list(flight.system.input_names)
    vn, ve = (channels.index("vn"), channels.index("ve")) if "vn" in channels else (-1, -1)
    return _core.FlightFilterSimulator(
        sim, model.starts, model.Phi, model.process_noise(sigma), model.C, model.N,
        model.initial_covariance(sigma),
        np.array([record.noise_std[c] ** 2 for c in channels]), model.basis, model.H,
        [names.index(g) for g in GUSTS], vn, ve, record.channel("psi"),
        np.column_stack([record.channel(c) for c in channels]))


def fit_records_filter_error(records, params="lateral", channels=None, effects=(), holdout=(), bounds=None,
                             start: dict | None = None, max_iterations: int | None = None, progress=True,
                             n_threads: int | None = None) -> FlightFit:
    """Filter-error fit of the named parameters (or groups) to one or several records (shared
    parameters; one gust intensity for all). R is the records' noise_std^2, as the filter's.
    Arguments as fit_records."""
    recs, holdout = _records(records), _records(holdout)
    check_distinct(recs, holdout)
    effects = parse_effects(effects)
    gust_cfg = settings("diagnosis")["candidates"]["turbulence"]
    say("[filter error] 1/3 output-error fit (the start)")
    oe = fit_records(recs, params=params, channels=channels, effects=effects, bounds=bounds, start=start,
                     max_iterations=max_iterations, progress=progress, noise="record", n_threads=n_threads)
    channels, fitted = oe.channels, oe.parameters
    values = dict(start or {}) | oe.fitted_values
    flight = Flight.build(effects=effects, params={k: v for k, v in values.items() if k not in SENSOR_PARAMETERS})

    say("[filter error] 2/3 gust intensities on the output-error residuals")
    # The gust model along each record's flight at the start, for the intensities and the gains alike.
    problems = [_record_problem(flight, rec, M, Y, channels, effects)
                for rec, M, Y in simulate_records(flight, recs, oe.fitted_values, channels, effects)]
    sigma, sigma_std, _ = fit_gust_intensities(problems, float(gust_cfg["sigma_start_ms"]),
                                               gust_cfg["sigma_bounds_ms"], float(gust_cfg["ftol"]),
                                               float(gust_cfg["hessian_step"]))
    say("[filter error] gust intensities " + ", ".join(f"sigma_{g} {s:.3g} m/s" for g, s in zip(GUST_NAMES, sigma)))

    say("[filter error] 3/3 parameters by the DAE filter's innovations")
    theta0 = np.array([values[n] for n in fitted])
    filters = [record_filter(flight, rec, fitted, channels, sigma, model, effects)
               for rec, (model, _, _) in zip(recs, problems)]
    stacked = _core.StackedSimulator(len(fitted))
    for f in filters:
        stacked.add_record(f, list(range(len(fitted))))
    W = np.vstack([np.where(np.isnan(np.column_stack([rec.channel(c) for c in channels])), np.nan, 0.0)
                   for rec in recs])
    opts = estimator_options(fitted, channels, recs, theta0, bounds,
                             max_iterations or settings("fitting")["filter_error"]["max_iterations"],
                             available_cores() if n_threads is None else n_threads)
    opts.R = np.ones(len(channels))   # the outputs are whitened
    opts.estimate_R = False
    opts.max_outer_iterations = 1     # no noise updates: each would restart Levenberg-Marquardt's trust region
    res = _core.estimate_output_error(stacked, W, theta0, opts, _progress if progress is True else (progress or None))
    theta = np.asarray(res.theta)
    passes = [f.run(theta) for f in filters]
    residuals = np.vstack([p["whitened"] for p in passes])
    predicted = np.vstack([p["predicted"] for p in passes])
    noise = {f"sigma_{g}_ms": float(s) for g, s in zip(GUST_NAMES, sigma)}
    result = _result("filter-error", _Outputs(channels), fitted, res, residuals, predicted, noise)
    result.cost = float(sum(p["neg_log_likelihood"] for p in passes))
    # The channels' statistics are of whitened innovations against zero: a Theil coefficient means nothing there.
    result.channels = {c: dataclasses.replace(st, theil=float("nan")) for c, st in result.channels.items()}
    limit = float(settings("fitting")["filter_error"]["max_innovation_ratio"])
    ratio = np.nanmean(residuals ** 2, axis=0)
    if np.any(ratio > limit):
        result.warnings.append(
            "filter error: the whitened innovations of " +
            ", ".join(f"{c} ({r:.2f})" for c, r in zip(channels, ratio) if r > limit) +
            f" have a mean square above {limit:g} (1 where the gust model accounts for the misfit): the gust "
            "model does not explain those channels and the filter-error estimates are then biased; compare them "
            "with the output-error fit (fit.json 'output_error'; docs/estimation.md, \"Turbulent records\")")
        say("[filter error] warning: " + result.warnings[-1])
    fit = FlightFit(result, channels, fitted, [str(r.source or r.name) for r in recs],
                    fitted_values={n: float(v) for n, v in zip(fitted, theta)}, effects=oe.effects,
                    output_error=oe,
                    process_noise_std={f"sigma_{g}_ms": float(d) for g, d in zip(GUST_NAMES, sigma_std)})
    for rec, p in zip(recs, passes):
        fit.series.append(dict(t=rec.t, delta_l=rec.channel("delta_l"), delta_r=rec.channel("delta_r"),
                               measured=np.column_stack([rec.channel(c) for c in channels]),
                               simulated=p["predicted"], name=str(rec.name)))
    if holdout:
        R = np.diag([recs[0].noise_std[c] ** 2 for c in channels])
        fit.holdout = holdout_statistics(flight, holdout, fit.fitted_values, channels, R, effects)
    return fit
