"""Maximum-likelihood fits of the flying ALEX to flight records (the paper's
FITLAB step): output error in C++ (Ceres Levenberg-Marquardt with the
noise covariance relaxed, parallel finite differences over simulator
clones); this module only assembles the records and reads the result.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _core
from ..config import settings
from ..mechanics.effects import parse_effects
from ..mechanics.flight import Flight
from ..parallel import available_cores
from ..progress import say
from ..records.record import Record, RecordError, check_distinct, read_record, require_channels
from ..records.sensors import SENSOR_CHANNELS, meta_for_channels, sensor_config
from ..records.synthetic import initial_heading
from .estimation import FitResult, _result, set_record_layout



@dataclass
class FlightFit:
    """A fit of flight records, and how the fitted model does on hold-out records."""
    result: FitResult
    channels: list[str]
    parameters: list[str]
    records: list[str]
    holdout: dict = field(default_factory=dict)
    fitted_values: dict = field(default_factory=dict)
    effects: list = field(default_factory=list)   # the model's effects: {name, side, values} before the fit
    series: list = field(default_factory=list)   # per record: dict(t, delta_l, delta_r, measured, simulated)
    output_error: "FlightFit | None" = None      # a filter-error fit's start, for comparison
    process_noise_std: dict = field(default_factory=dict)   # a filter-error fit's: std of its process noise

    def to_json(self) -> dict:
        r = self.result
        out = {"parameters": {n: {"value": e.value, "std": e.std, "cramer_rao_std": e.cramer_rao_std,
                                  "start": e.start, "inflation": float(f)}
                              for (n, e), f in zip(r.parameters.items(), r.inflation)},
               "cost": float(r.cost), "cost_initial": float(r.cost_initial), "converged": bool(r.converged),
               "iterations": int(r.iterations),
               "channels": {c: {"rms": float(s.rms), "theil": float(s.theil), "ljung_box_p": float(s.ljung_box_p),
                                "R": float(r.R[j, j])} for j, (c, s) in enumerate(r.channels.items())},
               "correlation": {"names": r.names, "matrix": np.asarray(r.correlation).tolist()},
               "highly_correlated": [[a, b, float(c)] for a, b, c in r.highly_correlated],
               "weak_directions": r.weak_directions(),
               "rank_deficient": bool(r.rank_deficient), "warnings": list(r.warnings),
               "records": self.records, "effects": self.effects,
               "history": [{"iteration": h["iteration"], "cost": float(h["cost"])} for h in r.history]}
        out["method"] = r.method
        if r.process_noise:
            out["process_noise"] = {n: {"value": float(v), "std": self.process_noise_std.get(n)}
                                    for n, v in r.process_noise.items()}
        if self.output_error is not None:
            out["output_error"] = {"parameters": {n: {"value": e.value, "std": e.std}
                                                  for n, e in self.output_error.result.parameters.items()},
                                   "cost": float(self.output_error.result.cost)}
        if self.holdout:
            out["holdout"] = self.holdout
        return out


def _records(records) -> list[Record]:
    return [r if isinstance(r, Record) else read_record(r) for r in records]


# Measurement-side parameters (the sensor model's, not the system's), fitted after the system's.
SENSOR_PARAMETERS = tuple(_core.sensor_parameter_names())


def _parameter_names(flight: Flight, params) -> list[str]:
    """System parameters first, then measurement-side ones (the simulator's theta order)."""
    if isinstance(params, str):
        params = [params]
    names = []
    for p in params:
        names += flight.description.groups.get(p, [p])
    for n in names:
        if n not in flight.system.parameter_names and n not in SENSOR_PARAMETERS:
            raise ValueError(f"unknown parameter '{n}' (groups: {', '.join(flight.description.groups)})")
    if len(set(names)) != len(names):
        raise ValueError(f"a parameter is named twice in {names}")
    return [n for n in names if n not in SENSOR_PARAMETERS] + [n for n in names if n in SENSOR_PARAMETERS]


def record_simulator(flight: Flight, record: Record, fitted: list[str], channels: list[str], effects=(),
                     params: dict | None = None, retrim: bool = True,
                     jacobian: str | None = None, threads: int = 1, gusts=None) -> _core.FlightOutputSimulator:
    """The C++ simulator of one record: its inputs, initial heading and camera (and gusts, one row of
    gust_u, gust_v, gust_w per sample, if given)."""
    require_channels(record, ["delta_l", "delta_r", "psi"] + channels)
    t = record.t - record.t[0]
    dl, dr = record.channel("delta_l"), record.channel("delta_r")
    if np.isnan(dl).any() or np.isnan(dr).any():
        raise RecordError(f"{record.source}: the inputs delta_l, delta_r have missing samples")
    trim = flight.trim(float(dl[0]), float(dr[0]), heading=initial_heading(record), params=params,
                       position=tuple(settings("fitting")["start_position_ned_m"]))
    cfg = sensor_config(flight.description, meta_for_channels(record.meta, channels), effects)
    opt = _core.SimulationOptions()
    opt.rtol = settings("fitting")["rtol"]
    jacobian = jacobian or settings("fitting")["jacobian"]
    if jacobian not in ("differences", "sensitivities"):
        raise ValueError(f"jacobian must be 'differences' or 'sensitivities', not {jacobian!r}")
    names = list(flight.system.parameter_names)
    return _core.FlightOutputSimulator(
        flight.system, flight.parameter_vector(params), [names.index(n) for n in fitted if n not in SENSOR_PARAMETERS],
        flight.input_table(t, dl, dr, gusts), trim.q, trim.v, retrim, t, cfg,
        [SENSOR_CHANNELS.index(c) for c in channels], opt, [n for n in fitted if n in SENSOR_PARAMETERS],
        idas_sensitivities=jacobian == "sensitivities", sensitivity_threads=threads)


def _progress(info):
    dec = "" if math.isnan(info.decrement) else f"  Gauss-Newton decrement {info.decrement:.3g}"
    say(f"[fit] iteration {info.iteration:3d}  noise update {info.outer:2d}  cost {info.cost:.8g}{dec}"
        f"{'' if info.step_accepted else '  (step rejected)'}")


class _Outputs:  # what estimation._result reads of a model
    def __init__(self, outputs):
        self.outputs = outputs


def simulate_records(flight: Flight, records, fitted: dict, channels: list[str], effects=()):
    """[(record, measured M, simulated Y)] of records flown with their own inputs
    and the given parameter values."""
    names = _parameter_names(flight, list(fitted))
    theta = np.array([fitted[n] for n in names])
    out = []
    for rec in _records(records):
        sim = record_simulator(flight, rec, names, channels, effects)
        out.append((rec, np.column_stack([rec.channel(c) for c in channels]), sim.simulate(theta)))
    return out


def holdout_statistics(flight: Flight, records, fitted: dict, channels: list[str], R: np.ndarray,
                       effects=()) -> dict:
    """Cost (negative log-likelihood per sample with the fit's R) and per-channel
    RMS / Theil of records not used in the fit, simulated with their own inputs."""
    cost, n = 0.0, 0
    sq = {c: [] for c in channels}
    theil_den = {c: [0.0, 0.0] for c in channels}
    for rec, M, Y in simulate_records(flight, records, fitted, channels, effects):
        E = M - Y
        for j, c in enumerate(channels):
            ok = ~np.isnan(E[:, j])
            e = E[ok, j]
            cost += 0.5 * np.sum(e**2) / R[j, j] + 0.5 * ok.sum() * math.log(R[j, j])
            n += ok.sum()
            sq[c].append(e**2)
            theil_den[c][0] += np.sum(M[ok, j] ** 2)
            theil_den[c][1] += np.sum(Y[ok, j] ** 2)
    out = {"cost": float(cost / max(n, 1)), "channels": {}}
    for c in channels:
        e2 = np.concatenate(sq[c])
        rms = float(np.sqrt(e2.mean()))
        k = len(e2)
        theil = rms / (math.sqrt(theil_den[c][0] / k) + math.sqrt(theil_den[c][1] / k))
        out["channels"][c] = {"rms": rms, "theil": float(theil)}
    return out


def estimator_options(fitted, channels, recs, theta0, bounds, max_iterations, n_threads, iteration_budget=None):
    """The estimator's options of a flight fit (data/fitting.toml), with bounds {name: (lo, hi)}
    (None: open) checked against the start theta0; iteration_budget: Levenberg-Marquardt
    iterations of the whole fit, over all its runs (None: none)."""
    cfg = settings("fitting")
    opts = _core.OutputErrorOptions()
    opts.parameter_names = fitted
    opts.output_names = channels
    set_record_layout(opts, [rec.t for rec in recs])
    opts.max_iterations = int(max_iterations or cfg["max_iterations"])
    opts.max_outer_iterations = int(cfg["max_noise_updates"])
    opts.max_total_iterations = int(iteration_budget or 0)
    opts.tolerance = float(cfg["tolerance"])
    opts.decrement_tolerance = float(cfg["decrement_tolerance"])
    opts.rejected_step_decrement = float(cfg["rejected_step_decrement"])
    opts.speculation_decrement = float(cfg["speculation_decrement"])
    opts.fd_step = float(cfg["fd_step"])
    opts.n_threads = int(n_threads)
    lower, upper = np.full(len(fitted), -np.inf), np.full(len(fitted), np.inf)
    for n, (lo, hi) in (bounds or {}).items():
        if n not in fitted:
            raise ValueError(f"bounds given for '{n}', which is not fitted")
        i = fitted.index(n)
        if not ((lo is None or lo <= theta0[i]) and (hi is None or theta0[i] <= hi)):
            raise ValueError(f"bounds of '{n}' exclude its start value {theta0[i]}")
        lower[i] = -np.inf if lo is None else lo
        upper[i] = np.inf if hi is None else hi
    opts.lower, opts.upper = lower, upper
    return opts


def fit_records(records, params="lateral", channels=None, effects=(), holdout=(), bounds=None,
                start: dict | None = None, max_iterations: int | None = None, progress=True,
                noise: str = "estimate", n_threads: int | None = None, jacobian: str | None = None,
                iteration_budget: int | None = None) -> FlightFit:
    """Output-error fit of the named parameters (or groups: "lateral",
    "longitudinal") to one or several records at once (shared parameters).
    effects: effect specs (as parse_effects) switched on in the model; their
    parameters can be fitted by their names "effect.param".
    n_threads: threads for the Jacobian, sensitivity runs or difference columns (None: the
    cores this process may run on; threads beyond the cores only repeat work, each
    sensitivity thread integrates the states again).
    jacobian: "sensitivities" (IDAS) or "differences" (None: data/fitting.toml).
    iteration_budget: Levenberg-Marquardt iterations of the whole fit, rejected trial steps
    included, over all its runs (a run restarts when a parameter settles on a bound, and after
    each noise update); None: max_iterations per run only."""
    cfg = settings("fitting")
    recs, holdout = _records(records), _records(holdout)
    check_distinct(recs, holdout)
    effects = parse_effects(effects)
    flight = Flight.build(effects=effects,
                          params={k: v for k, v in (start or {}).items() if k not in SENSOR_PARAMETERS})
    fitted = _parameter_names(flight, params)
    channels = list(channels or cfg["channels"])
    if n_threads is None:
        n_threads = available_cores()
    stacked = _core.StackedSimulator(len(fitted))
    keep = []
    for rec in recs:
        sim = record_simulator(flight, rec, fitted, channels, effects, jacobian=jacobian,
                               threads=int(n_threads))
        keep.append(sim)
        stacked.add_record(sim, list(range(len(fitted))))
    Y = np.vstack([np.column_stack([rec.channel(c) for c in channels]) for rec in recs])
    p0 = flight.parameter_vector()
    names = list(flight.system.parameter_names)
    theta0 = np.array([p0[names.index(n)] if n in names else float((start or {}).get(n, 0.0)) for n in fitted])
    opts = estimator_options(fitted, channels, recs, theta0, bounds, max_iterations, n_threads, iteration_budget)
    if noise == "record":   # R fixed at the records' stated sensor noise: one Levenberg-Marquardt run
        opts.R = np.array([recs[0].noise_std[c] ** 2 for c in channels])
        opts.estimate_R = False
    elif noise != "estimate":
        raise ValueError(f"noise must be 'estimate' or 'record', not {noise!r}")
    res = _core.estimate_output_error(stacked, Y, theta0, opts, _progress if progress is True else (progress or None))
    result = _result("output-error", _Outputs(channels), fitted, res, np.asarray(res.residuals),
                     np.asarray(res.Y_model), {})
    fit = FlightFit(result, channels, fitted, [str(r.source or r.name) for r in recs],
                    fitted_values={n: float(v) for n, v in zip(fitted, res.theta)},
                    effects=[{"name": e.name, "side": e.side,
                              "values": dict(e.params) if e.side == "measurement" else
                              {k.split(".", 1)[1]: float(v) for k, v in flight.parameters.items()
                               if k.startswith(e.name + ".")}} for e in effects])
    row = 0
    for rec in recs:
        n = len(rec.t)
        sim = np.asarray(res.Y_model)[row:row + n]
        fit.series.append(dict(t=rec.t, delta_l=rec.channel("delta_l"), delta_r=rec.channel("delta_r"),
                               measured=Y[row:row + n], simulated=sim, name=str(rec.name)))
        row += n
    if holdout:
        fit.holdout = holdout_statistics(flight, holdout, fit.fitted_values, channels, np.asarray(res.R), effects)
    return fit
