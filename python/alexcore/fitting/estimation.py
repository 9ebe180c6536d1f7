"""Maximum-likelihood parameter estimation of state-space models (output error, filter error).

A model is written in Python as ``dx/dt = f(t, x, u, p)``, ``y = h(t, x, u, p)``;
the time integration (RK4 at the data samples, inputs linearly interpolated,
optional sub-steps) and the estimator (Levenberg-Marquardt in Ceres, noise
covariances estimated alternately) run in the C++ core, calling back into
Python for ``f`` and ``h``.

``p`` is a :class:`Parameters` view of *all* model parameters (fitted and
fixed): ``p["CLa"]`` and ``p.CLa`` both work, values are Python floats.
``x`` and ``u`` are 1-D float arrays in the order of ``states`` / ``inputs``.

    model = StateSpaceModel(states=[...], inputs=[...], outputs=[...],
                            parameters={"CLa": 5.4, ...}, f=f, h=h, x0=[...])
    result = fit(model, t, u, y, params=["CLa", ...])          # output error
    result = fit(model, t, u, y, params=[...], method="filter-error")
    print(result)                     # table: estimates, Cramer-Rao std, R, whiteness
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .. import _core
from .._core import ModelError
from ..parallel import available_cores
from ..progress import say

METHODS = ("output-error", "filter-error")


class Parameters(Mapping):
    """All parameters of a model by name, as passed to ``f`` and ``h`` (``p["a"]`` or ``p.a``)."""

    def __init__(self, names, values):
        self.__dict__.update(zip(names, values))   # plain attributes: p.a is a dictionary look-up

    def __getitem__(self, name):
        return self.__dict__[name]

    def __iter__(self):
        return iter(self.__dict__)

    def __len__(self):
        return len(self.__dict__)

    def __repr__(self):
        return "Parameters(" + ", ".join(f"{k}={v:.6g}" for k, v in self.__dict__.items()) + ")"


class StateSpaceModel:
    """A model dx/dt = f(t, x, u, p), y = h(t, x, u, p) with named states, inputs, outputs and parameters."""

    def __init__(self, states, inputs, outputs, parameters, f, h, x0, substeps=1, input_interpolation="linear"):
        self.states, self.inputs, self.outputs = list(states), list(inputs), list(outputs)
        for kind, names in (("state", self.states), ("input", self.inputs), ("output", self.outputs),
                            ("parameter", list(parameters))):
            if len(set(names)) != len(names):
                raise ModelError(f"duplicate {kind} names in {names}")
        self.parameters = {str(k): float(v) for k, v in dict(parameters).items()}
        self.x0 = np.asarray(x0, dtype=float).copy()
        if self.x0.shape != (len(self.states),):
            raise ModelError(f"x0 has {self.x0.size} entries, the model has {len(self.states)} states")
        if not callable(f) or not callable(h):
            raise ModelError("f and h must be callables (t, x, u, p) -> array")
        self.f, self.h = f, h
        self.substeps, self.input_interpolation = int(substeps), input_interpolation
        self._index = {name: i for i, name in enumerate(self.parameters)}

    @property
    def parameter_names(self):
        return list(self.parameters)

    def parameter_vector(self, overrides=None):
        p = dict(self.parameters)
        for name, value in (overrides or {}).items():
            self._check_name(name)
            p[name] = float(value)
        return np.array([p[n] for n in self.parameters])

    def _check_name(self, name):
        if name not in self._index:
            raise ModelError(f"model has no parameter {name!r} (it has {', '.join(self.parameters)})")

    def system(self):
        """The C++ StateSpaceSystem that calls back into f and h."""
        names, f, h = list(self.parameters), self.f, self.h
        cache = {}

        def view(p):
            # p changes once per simulation, not per call: build its view once.
            key = p.tobytes()
            if key not in cache:
                cache.clear()
                cache[key] = Parameters(names, p.tolist())
            return cache[key]

        def fw(t, x, u, p):
            return np.asarray(f(t, x, u, view(p)), dtype=float).ravel()

        def hw(t, x, u, p):
            return np.asarray(h(t, x, u, view(p)), dtype=float).ravel()

        return _core.CallbackStateSpaceSystem(len(self.states), len(self.inputs), len(self.outputs),
                                              len(self.parameters), fw, hw)

    def simulator(self, t, u, p=None, x0=None, free_parameters=(), free_states=()):
        """The C++ OutputSimulator of one record; theta = [free parameters, free initial states]."""
        t, u = _record_arrays(self, t, u)
        for name in free_parameters:
            self._check_name(name)
        return _core.StateSpaceSimulator(
            self.system(), t, u, self.parameter_vector(p), self.x0 if x0 is None else np.asarray(x0, float),
            [self._index[n] for n in free_parameters], [self._state_index(s) for s in free_states],
            self.substeps, self.input_interpolation)

    def simulate(self, t, u, p=None, x0=None):
        """Outputs (N x outputs) for parameter overrides p (name -> value) and initial state x0."""
        sim = self.simulator(t, u, p, x0)
        return sim.simulate(np.zeros(0))

    def _state_index(self, name):
        if name not in self.states:
            raise ModelError(f"model has no state {name!r} (it has {', '.join(self.states)})")
        return self.states.index(name)


@dataclass
class Estimate:
    value: float
    std: float              # the std to use: Cramer-Rao corrected for coloured residuals (inf: not identifiable)
    start: float
    cramer_rao_std: float   # the plain Cramer-Rao std (white residuals assumed): smaller when they are coloured

    @property
    def relative_std(self):
        return self.std / abs(self.value) if self.value != 0 else float("inf")


@dataclass
class ChannelStats:
    n: int
    mean: float
    rms: float
    theil: float
    autocorrelation: np.ndarray
    ljung_box: float
    ljung_box_dof: int
    ljung_box_p: float
    outside_band: float   # fraction of autocorrelation lags outside the 95 % white-noise band


@dataclass
class FitResult:
    method: str
    names: list                      # every estimated quantity, in theta order (params first)
    parameters: dict                 # name -> Estimate
    correlation: np.ndarray          # over `names`
    covariance: np.ndarray
    residuals: object                # N x outputs (list of them for several records); NaN = skipped
    model_outputs: object            # simulated (output error) or predicted (filter error) outputs
    R: np.ndarray                    # measurement-noise covariance (outputs x outputs, diagonal)
    process_noise: dict              # filter error: state -> process-noise std; else {}
    cost: float                      # negative log-likelihood (without the 2 pi constant)
    cost_initial: float
    converged: bool
    iterations: int
    history: list                    # one dict per Levenberg-Marquardt iteration
    channels: dict                   # output name -> ChannelStats
    highly_correlated: list          # (name, name, r) with |r| > threshold
    rank_deficient: bool
    unidentifiable: list
    singular_values: np.ndarray
    directions: np.ndarray           # columns: parameter directions (normalised units), least identifiable last
    inflation: np.ndarray            # per parameter: std / std if it alone were estimated
    warnings: list = field(default_factory=list)
    message: str = ""

    def weak_directions(self, ratio: float = 0.05) -> list[dict]:
        """The directions of the information matrix whose singular value is below ``ratio`` x the
        largest, least identifiable first: {"singular_value_ratio", "loadings": name -> loading}
        (loadings of the unit vector in column-normalised parameter units, largest first)."""
        s = np.asarray(self.singular_values)
        out = []
        for k in np.argsort(s):
            if s.size == 0 or s[k] >= ratio * s.max():
                break
            v = self.directions[:, k]
            order = np.argsort(-np.abs(v))
            out.append({"singular_value_ratio": float(s[k] / s.max()),
                        "loadings": {self.names[i]: float(v[i]) for i in order if abs(v[i]) >= 0.1}})
        return out

    def __str__(self):
        lines = [f"{self.method} fit: {self.message}, {self.iterations} iterations, "
                 f"cost {self.cost_initial:.6g} -> {self.cost:.6g}",
                 f"{'parameter':<16}{'estimate':>14}{'std':>12}{'CR std':>12}{'std %':>9}{'start':>14}"]
        for name, e in self.parameters.items():
            lines.append(f"{name:<16}{e.value:>14.6g}{e.std:>12.4g}{e.cramer_rao_std:>12.4g}"
                         f"{100 * e.relative_std:>9.2f}{e.start:>14.6g}")
        lines.append(f"{'channel':<10}{'R':>12}{'RMS':>12}{'Theil':>8}{'Ljung-Box Q':>13}{'p':>10}")
        for j, (name, c) in enumerate(self.channels.items()):
            lines.append(f"{name:<10}{self.R[j, j]:>12.4g}{c.rms:>12.4g}{c.theil:>8.3f}"
                         f"{c.ljung_box:>13.1f}{c.ljung_box_p:>10.2g}")
        for name, s in self.process_noise.items():
            lines.append(f"process noise std {name}: {s:.4g}")
        for a, b, r in self.highly_correlated:
            lines.append(f"highly correlated: {a} / {b}: r = {r:+.3f}")
        for d in self.weak_directions():
            lines.append(f"weak direction (singular value {d['singular_value_ratio']:.2g} x largest): "
                         + ", ".join(f"{v:+.2f} {n}" for n, v in d["loadings"].items()))
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def plot(self, path, t=None):
        """Measured and model outputs per channel, residuals beneath, as a PNG (written whole)."""
        from ..reports.fit import plot_estimate
        plot_estimate(self, path, t)

    def most_correlated(self):
        """(name, name, r) of the pair with the largest |r|."""
        c = np.abs(self.correlation - np.eye(len(self.names)))
        i, j = np.unravel_index(np.argmax(c), c.shape)
        return self.names[min(i, j)], self.names[max(i, j)], float(self.correlation[i, j])


def _record_arrays(model, t, u):
    t = np.asarray(t, dtype=float).ravel()
    u = np.asarray(u, dtype=float)
    if u.ndim == 1 and len(model.inputs) == 1:
        u = u[:, None]
    if u.ndim != 2 or u.shape != (t.size, len(model.inputs)):
        raise ModelError(f"u must be (N x {len(model.inputs)}) for N = {t.size} samples, got {u.shape}")
    return t, u


def _measurements(model, t, y, channels):
    y = np.array(y, dtype=float)
    if y.ndim != 2 or y.shape != (t.size, len(model.outputs)):
        raise ModelError(f"y must be (N x {len(model.outputs)}) for N = {t.size} samples, got {y.shape}")
    if channels is not None:
        for name in channels:
            if name not in model.outputs:
                raise ModelError(f"model has no output {name!r} (it has {', '.join(model.outputs)})")
    return y


def _progress_printer(method):
    def show(info):
        say(f"[{method}] iteration {info.iteration:3d}  noise update {info.outer:2d}  "
            f"cost {info.cost:.8g}  step {info.step_norm:.3g}{'' if info.step_accepted else '  (rejected)'}")
    return show


def _bounds(names, bounds, default_lower=None):
    lower = np.full(len(names), -np.inf)
    upper = np.full(len(names), np.inf)
    if default_lower:
        for i, v in default_lower.items():
            lower[i] = v
    for name, (lo, hi) in (bounds or {}).items():
        base = [i for i, n in enumerate(names) if n == name or n.startswith(name + "[")]
        if not base:
            raise ModelError(f"bounds given for {name!r}, which is not estimated ({', '.join(names)})")
        for i in base:
            lower[i] = -np.inf if lo is None else lo
            upper[i] = np.inf if hi is None else hi
    return lower, upper


def _options(opts, names, outputs, bounds, max_iterations, tolerance, finite_difference, default_lower=None):
    opts.parameter_names = names
    opts.output_names = outputs
    opts.lower, opts.upper = _bounds(names, bounds, default_lower)
    opts.max_iterations = int(max_iterations)
    opts.tolerance = float(tolerance)
    opts.finite_difference = finite_difference
    opts.n_threads = available_cores()   # difference columns over model clones
    return opts


def fit(model, t, u, y, params=None, method="output-error", *, bounds=None, channels=None, weights=None,
        R=None, estimate_x0=False, x0=None, per_record=(), process_noise_states=None, process_noise=None,
        max_iterations=10, max_noise_updates=25, tolerance=1e-6, finite_difference="forward",
        progress=True):
    """Maximum-likelihood fit of ``params`` (names; default all) of a StateSpaceModel.

    t (N,), u (N x inputs), y (N x outputs, NaN = missing); lists of them fit several
    records at once (output error): parameters are shared, except those named in
    ``per_record`` (e.g. biases) and the initial states, which each record gets its own.

    bounds: name -> (lower, upper) (None = open); channels: output names to fit (default all);
    weights: output name -> weight (multiplies R^-1); R: fixed measurement-noise variances per
    output (name -> variance or array) instead of estimating them; estimate_x0: True or a list
    of state names; x0: initial state (a list of them for several records);
    process_noise_states / process_noise: filter error, the states with process noise
    (default all) and start values of their noise std (default from the simulated motion);
    max_iterations: Levenberg-Marquardt iterations between noise-covariance updates;
    progress: True prints a line per iteration to stderr, a callable gets each IterationInfo.
    """
    if method not in METHODS:
        raise ModelError(f"unknown method {method!r} (one of {', '.join(METHODS)})")
    params = list(model.parameters) if params is None else list(params)
    if not params and not estimate_x0 and method == "output-error":
        raise ModelError("nothing to estimate: give params or estimate_x0")
    for name in list(params) + list(per_record):
        model._check_name(name)
    if len(set(params)) != len(params):
        raise ModelError(f"parameters named twice in {params}")
    for name in per_record:
        if name not in params:
            raise ModelError(f"per-record parameter {name!r} is not among the fitted params")
    several = isinstance(t, (list, tuple))
    records = list(zip(t, u, y)) if several else [(t, u, y)]
    x0s = (list(x0) if several else [x0]) if x0 is not None else [None] * len(records)
    if len(x0s) != len(records):
        raise ModelError(f"x0 given for {len(x0s)} records, there are {len(records)}")
    x0_states = (list(model.states) if estimate_x0 is True else list(estimate_x0 or []))
    for s in x0_states:
        model._state_index(s)
    if callable(progress):
        callback = progress
    else:
        callback = _progress_printer(method) if progress else None

    if method == "filter-error":
        if several or per_record or x0_states:
            raise ModelError("filter error fits one record, without initial-state or per-record parameters")
        return _fit_filter_error(model, records[0], x0s[0], params, bounds, channels, R, process_noise_states,
                                 process_noise, max_iterations, max_noise_updates, tolerance, finite_difference,
                                 callback)

    shared = [n for n in params if n not in per_record]
    names = list(shared)
    stacked = _core.StackedSimulator(len(shared) + len(records) * (len(per_record) + len(x0_states)))
    ys, ts, keep = [], [], []
    for r, (tr, ur, yr) in enumerate(records):
        tr, ur = _record_arrays(model, tr, ur)
        ys.append(_measurements(model, tr, yr, channels))
        ts.append(tr)
        tag = f"[{r}]" if several else ""
        own = [f"{n}{tag}" for n in per_record] + [f"x0.{s}{tag}" for s in x0_states]
        index = [names.index(n) for n in shared] + list(range(len(names), len(names) + len(own)))
        names += own
        sim = model.simulator(tr, ur, None, x0s[r], shared + list(per_record), x0_states)
        keep.append(sim)
        stacked.add_record(sim, index)
    Y = np.vstack(ys)
    opts = _options(_core.OutputErrorOptions(), names, model.outputs, bounds, max_iterations, tolerance,
                    finite_difference)
    opts.max_outer_iterations = int(max_noise_updates)
    set_record_layout(opts, ts)
    w = np.ones(len(model.outputs))
    if weights is not None:
        w = _per_output(model, weights, 1.0)
    if channels is not None:
        w = np.where([o in channels for o in model.outputs], w, 0.0)
    opts.weights = w
    if R is not None:
        opts.R = _per_output(model, R, np.nan)
        opts.estimate_R = False
    theta0 = np.concatenate([keep[0].theta()] + [s.theta()[len(shared):] for s in keep[1:]])
    res = _core.estimate_output_error(stacked, Y, theta0, opts, callback)
    split = np.cumsum([len(yr) for yr in ys])[:-1]
    residuals = np.split(np.asarray(res.residuals), split) if several else np.asarray(res.residuals)
    outputs = np.split(np.asarray(res.Y_model), split) if several else np.asarray(res.Y_model)
    return _result(method, model, names, res, residuals, outputs, {})


def set_record_layout(opts, times) -> None:
    """The sample times (for messages) and the first row of each record after the first (the
    corrected bounds do not correlate two records) of records stacked row-wise, one array of
    times per record."""
    opts.sample_times = np.concatenate(times)
    opts.record_starts = [int(k) for k in np.cumsum([len(t) for t in times])[:-1]]


def _per_output(model, values, missing):
    if isinstance(values, Mapping):
        v = np.full(len(model.outputs), missing, dtype=float)
        for name, x in values.items():
            if name not in model.outputs:
                raise ModelError(f"model has no output {name!r} (it has {', '.join(model.outputs)})")
            v[model.outputs.index(name)] = x
    else:
        v = np.asarray(values, dtype=float).ravel()
    if v.shape != (len(model.outputs),) or np.isnan(v).any():
        raise ModelError(f"give a value for each of the outputs {', '.join(model.outputs)}")
    return v


def _fit_filter_error(model, record, x0, params, bounds, channels, R, noise_states, noise_start,
                      max_iterations, max_noise_updates, tolerance, finite_difference, callback):
    t, u = _record_arrays(model, record[0], record[1])
    y = _measurements(model, t, record[2], channels)
    if channels is not None:
        y[:, [o not in channels for o in model.outputs]] = np.nan   # skipped like missing samples
    noise_states = list(model.states) if noise_states is None else list(noise_states)
    names = list(params) + [f"F.{s}" for s in noise_states]
    opts = _options(_core.FilterErrorOptions(), names, model.outputs, bounds, max_iterations, tolerance,
                    finite_difference, default_lower={len(params) + i: 0.0 for i in range(len(noise_states))})
    opts.max_outer_iterations = int(max_noise_updates)
    opts.process_noise_states = [model._state_index(s) for s in noise_states]
    if noise_start is not None:
        opts.process_noise = _per_state(model, noise_states, noise_start)
    if R is not None:
        opts.R = _per_output(model, R, np.nan)
        opts.estimate_R = False
    opts.set_integration(model.substeps, model.input_interpolation)
    x0 = model.x0 if x0 is None else np.asarray(x0, float)
    res = _core.estimate_filter_error(model.system(), t, u, y, model.parameter_vector(), x0,
                                      [model._index[n] for n in params], opts, callback)
    noise = {s: float(res.process_noise[model._state_index(s)]) for s in noise_states}
    return _result("filter-error", model, names, res, np.asarray(res.residuals), np.asarray(res.Y_model), noise)


def _per_state(model, states, values):
    if isinstance(values, Mapping):
        return np.array([float(values[s]) for s in states])
    v = np.asarray(values, dtype=float).ravel()
    if v.shape != (len(states),):
        raise ModelError(f"process_noise needs one value for each of {', '.join(states)}")
    return v


def _result(method, model, names, res, residuals, outputs, noise):
    cr = res.cramer_rao
    theta, theta0, cr_std = np.asarray(res.theta), np.asarray(res.theta0), np.asarray(cr.std)
    corrected = np.asarray(cr.corrected_std)
    std = corrected if corrected.size else cr_std
    channels = {name: ChannelStats(c.n, c.mean, c.rms, c.theil, np.asarray(c.autocorrelation), c.ljung_box,
                                   c.ljung_box_dof, c.ljung_box_p, c.outside_band)
                for name, c in zip(model.outputs, res.channels)}
    history = [dict(iteration=h.iteration, noise_update=h.outer, cost=h.cost, step_norm=h.step_norm,
                    accepted=h.step_accepted, theta=np.asarray(h.theta)) for h in res.history]
    return FitResult(
        method=method, names=names,
        parameters={n: Estimate(float(v), float(s), float(s0), float(c))
                    for n, v, s, s0, c in zip(names, theta, std, theta0, cr_std)},
        correlation=np.asarray(cr.correlation),
        covariance=np.asarray(cr.corrected_covariance if corrected.size else cr.covariance),
        residuals=residuals, model_outputs=outputs, R=np.asarray(res.R), process_noise=noise,
        cost=res.cost, cost_initial=res.cost_initial, converged=res.converged, iterations=res.iterations,
        history=history, channels=channels,
        highly_correlated=[(names[i], names[j], r) for i, j, r in cr.highly_correlated],
        rank_deficient=cr.rank_deficient, unidentifiable=[names[i] for i in cr.unidentifiable],
        singular_values=np.asarray(cr.singular_values), directions=np.asarray(cr.directions),
        inflation=np.asarray(cr.inflation), warnings=list(res.warnings), message=res.message)
