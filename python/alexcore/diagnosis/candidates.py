"""One candidate of one step: its effect switched on on top of the effects selected so far, the
parameters of all of them and the nominal ones refitted on the training records, the hold-out
records flown; then judged against the step's model on the hold-out records only. Turbulence, process
noise, is judged instead by the filter-error method (turbulence.py) about the step's model; once it
is selected, the candidates after it are judged by their hold-out residuals filtered as its own
were (the gusts' filter of the step)."""
from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property, partial

import numpy as np

from ..fitting.flight_fit import SENSOR_PARAMETERS, _parameter_names, fit_records, simulate_records
from ..interrupts import ignore_sigint
from ..mechanics.effects import Effect, measurement_effects, registry
from ..mechanics.flight import Flight
from . import statistics as st
from .settings import ALL_EFFECTS, CONFIG
from .turbulence import GustFilter, gap_reference, judge_turbulence, replicate_measurements


@dataclass
class Model:
    """The model of one step: the effects selected so far, every fitted value and its std, the
    training records, and the hold-out runs [(record, measured, simulated)] it gives; with
    turbulence among the effects, the hold-out runs are its filter's one-step predictions and
    `gusts` that filter."""
    effects: list[str]
    fitted: dict
    std: dict
    records: list
    holdout: list
    channels: list
    gusts: GustFilter | None = None

    def __post_init__(self):
        self.z = st.z2(self.holdout, self.channels)
        self.floors = st.noise_floor(self.holdout, self.channels)   # the white part of what this model leaves

    @cached_property
    def train(self) -> list:
        """The training runs [(record, measured, simulated)], flown when first read: of a step's
        candidates only the selected one's are ever read (its input-driven share, the gusts' fit)."""
        effects = [e for e in self.effects if e != "turbulence"]   # gusts: the filter's, not the simulation's
        return simulate_records(flight_of(effects), self.records, self.fitted, self.channels, effect_specs(effects))

    def gap_reference(self, pool):
        """With turbulence: the remaining-gap ratios of [unexplained] gap_replicates flights this model
        makes itself (turbulence.gap_reference), their flights dealt out over the executor `pool`
        (gap_replicate); None without. Made once."""
        if self.gusts is None:
            return None
        if "_gap_reference" not in self.__dict__:
            cfg = CONFIG["unexplained"]
            records = [rec for rec, _, _ in self.holdout]
            gust_step = float(cfg["gap_gust_step_s"])
            fly = lambda streams, read: list(pool.map(
                partial(gap_replicate, self.effects, self.fitted, self.gusts.sigma, records, read, gust_step), streams))
            self._gap_reference = gap_reference(
                flight_of(self.effects, self.fitted), measurement_effects(effect_specs(self.effects, self.fitted)),
                self.gusts, records, int(cfg["gap_replicates"]), int(CONFIG["significance"]["seed"]), fly)
        return self._gap_reference

    @cached_property
    def input_driven(self) -> dict:
        """The input-driven share of this model's residual (statistics.input_driven_share), computed
        once: the report, the turbulence judgement and the verdict all read it."""
        return st.input_driven_share(self.train, self.holdout, self.channels)


def _fixed(effects) -> dict:
    out = {}
    for name in effects:
        out.update(CONFIG["candidates"][name].get("fixed", {}))
    return out


def effect_specs(effects, fitted=None) -> list[Effect]:
    """The Effects of the effect names; measurement effects carry their fitted values (the sensor
    model takes them from here), process effects read theirs from the parameter vector (their
    defaults here only make the model file that the fitted values then override)."""
    fitted = fitted or {}
    out = []
    for name in effects:
        e = Effect(name)
        if e.side == "measurement":
            e = Effect.fitted(name, {k.split(".", 1)[1]: v for k, v in fitted.items() if k.startswith(name + ".")})
        out.append(e)
    return out


def flight_of(effects, fitted=None) -> Flight:
    """The flight model with the process effects switched on (turbulence aside: the filter judges
    it) and the fitted system values set."""
    system = {k: v for k, v in (fitted or {}).items() if k not in SENSOR_PARAMETERS}
    return Flight.build(effects=effect_specs([e for e in effects if e != "turbulence"]),
                        params={**_fixed(effects), **system})


def gap_replicate(effects, fitted, sigma, records, read, gust_step, stream):
    """Worker: one replicate of the model with `effects` at `fitted` for its gap reference
    (turbulence.replicate_measurements, from the random stream `stream`). Top level with
    picklable arguments (local pool or Dask)."""
    return replicate_measurements(flight_of(effects, fitted), measurement_effects(effect_specs(effects, fitted)), sigma,
                                  records, read, gust_step, np.random.default_rng(stream))


class Stopped(Exception):
    """Ends a refit from its iteration report (FarOut)."""


class FarOut:
    """The early stop of one refit, as its iteration report: a candidate whose own parameter has run
    outside the widest range the plausibility rule can allow (implausible: range_widening +
    range_std widths of its plausible range outside it, the std counting up to one width) cannot
    be named, so its refit ends once that parameter has lain there, further out each time, at the
    last `iterations` (diagnosis.toml [early_stop]) accepted steps in a row; a parameter slightly
    outside, or one turning back, is let run. `theta` and `stopped` are the values at the stop and
    why; `reports` and `rejected` count the Levenberg-Marquardt iteration reports (the start's
    included)."""

    def __init__(self, name, names):
        self.name, self.names = name, names
        self.keys = list(CONFIG["candidates"][name]["params"])
        self.far = CONFIG["attribution"]["range_widening"] + CONFIG["attribution"]["range_std"]
        self.outward = dict.fromkeys(self.keys, 0)
        self.last = dict.fromkeys(self.keys, 0.0)
        self.reports = self.rejected = 0
        self.theta, self.stopped = None, None

    def __call__(self, info):
        self.reports += 1
        self.rejected += not info.step_accepted
        if not info.step_accepted:
            return
        for key in self.keys:
            value = float(info.theta[self.names.index(key)])
            out = widths_outside(self.name, key, value)
            if out == self.last[key]:   # not moved (inside the range, or a new run's start)
                continue
            self.outward[key] = self.outward[key] + 1 if self.far < out > self.last[key] else 0
            self.last[key] = out
            if self.outward[key] >= CONFIG["early_stop"]["iterations"]:
                lo, hi, _ = plausible_range(self.name, key)
                self.theta = np.asarray(info.theta, dtype=float)
                self.stopped = (f"refit stopped at iteration {info.iteration}: {key} = {value:.4g}, "
                                f"{out:.2f} widths of its plausible range ({lo:g} to {hi:g}) outside it (implausible "
                                f"beyond {self.far:g} whatever its std), further out at each of the last "
                                f"{self.outward[key]} iterations; hold-out cost and shrink at the stop, not converged")
                raise Stopped(self.stopped)


def start_worker() -> None:
    """Initializer of a local refit worker: Ctrl-C is left to the parent (ignore_sigint); being this
    module's, it has the worker import the fit as it starts, not at its first refit."""
    ignore_sigint()


def refit(name, model_effects, train, holdout, start, channels, n_threads):
    """Worker: candidate `name` on top of `model_effects`, all their parameters and the nominal ones
    fitted from `start` (the step's values), unless stopped early (FarOut; its values at the stop, no
    std), within diagnosis.toml's max_iterations over all its Levenberg-Marquardt runs (not
    converged then: its values at the budget's end). Top level with picklable arguments (local
    pool or Dask)."""
    t0 = time.perf_counter()
    effects = [e for e in model_effects if e != "turbulence"] + [name]   # gusts: the filter's, not the fit's
    params = list(CONFIG["nominal_parameters"])
    bounds, first = {}, {}
    for e in effects:
        cand = CONFIG["candidates"][e]
        params += list(cand["params"])
        first.update(cand["params"])
        bounds.update({k: tuple(v) for k, v in cand.get("bounds", {}).items()})
    specs = effect_specs(effects)
    flight = flight_of(effects)
    watch = FarOut(name, _parameter_names(flight, params))
    try:
        fit = fit_records(train, params=params, channels=channels, effects=specs,
                          start={**_fixed(effects), **first, **start}, bounds=bounds,
                          max_iterations=CONFIG["max_iterations"], iteration_budget=CONFIG["max_iterations"],
                          progress=watch, noise="record", n_threads=n_threads)
        fitted, std = fit.fitted_values, {n: p.std for n, p in fit.result.parameters.items()}
        converged = fit.result.converged
    except Stopped:
        fitted, std, converged = dict(zip(watch.names, map(float, watch.theta))), {}, False
    return {"fitted": fitted, "std": std, "stopped": watch.stopped, "converged": converged,
            "holdout": [Y for _, _, Y in simulate_records(flight, holdout, fitted, channels, specs)],
            "iterations": watch.reports, "rejected": watch.rejected, "wall_s": time.perf_counter() - t0}


def plausible_range(name, key) -> tuple[float, float, bool]:
    """(lo, hi, magnitude) of a candidate's parameter: its plausible range (effects.toml's, or the
    candidate's `plausible` in diagnosis.toml), and whether only its upper end counts (a magnitude
    range: a small bias is a small effect, not an implausible one)."""
    effect, p = key.split(".", 1)
    spec = registry()[effect]["params"].get(p, {})
    lo, hi = CONFIG["candidates"][name].get("plausible", {}).get(key, spec.get("range", (-np.inf, np.inf)))
    return lo, hi, bool(spec.get("magnitude"))


def widths_outside(name, key, value) -> float:
    """How far a candidate's parameter value lies outside its plausible range, in widths of the
    range (0 inside)."""
    lo, hi, magnitude = plausible_range(name, key)
    return max(abs(value) - hi if magnitude else max(lo - value, value - hi), 0.0) / (hi - lo)


def implausible(name, fitted, std) -> list[str]:
    """The candidate's fitted parameters outside their plausible range (plausible_range), widened by
    range_widening of its width and by range_std standard deviations."""
    cfg = CONFIG["attribution"]
    out = []
    for key in CONFIG["candidates"][name]["params"]:
        lo, hi, magnitude = plausible_range(name, key)
        pad = cfg["range_widening"] * (hi - lo) + cfg["range_std"] * min(std.get(key, 0.0), abs(hi - lo))
        v = fitted[key]
        if magnitude:
            bad = abs(v) > hi + pad
        else:
            bad = not (lo - pad <= v <= hi + pad)
        if bad:
            out.append(f"{key} = {v:.4g} (plausible {lo:g} to {hi:g})")
    return out


def judge(name, out, model: Model, blks, channels) -> tuple[dict, Model]:
    """The candidate's entry against the step's model, and the model it would make."""
    sig = CONFIG["significance"]
    runs = [(rec, M, Y) for (rec, M, _), Y in zip(model.holdout, out["holdout"])]
    if model.gusts is not None:
        runs = model.gusts.runs(runs)
    new = Model(model.effects + [name], out["fitted"], out["std"], model.records, runs, channels, model.gusts)
    z = new.z
    J, J0 = st.cost(z), st.cost(model.z)
    rng = np.random.default_rng([sig["seed"], ALL_EFFECTS.index(name), len(model.effects)])
    lower = st.improvement_lower(blks, model.z, z, rng)
    fitted = out["fitted"]
    bad = [out["stopped"]] if out["stopped"] else implausible(name, fitted, out["std"])
    entry = {
        "effect": name, "holdout_cost": J, "step_shrink": 1.0 - J / J0,
        "significant": bool(1.0 - J / J0 >= sig["min_shrink"] and lower > 0.0), "bootstrap_lower": lower,
        "plausible": not bad, "implausible": bad,
        "params": {k.split(".", 1)[1]: {"value": fitted[k], "std": out["std"].get(k)}
                   for k in CONFIG["candidates"][name]["params"]},
        "masking_sigma": {n: (fitted[n] - model.fitted[n]) / max(model.std.get(n, 0.0), 1e-300)
                          for n in CONFIG["nominal_parameters"]},
        "channel_step_shrink": dict(zip(channels, map(float, 1.0 - st.channel_costs(z) / st.channel_costs(model.z)))),
        "converged": out["converged"], "wall_s": out["wall_s"]}
    if out["stopped"]:
        entry["stopped"] = True
    return entry, new


def failed(name, error) -> dict:
    return {"effect": name, "holdout_cost": None, "step_shrink": 0.0, "significant": False, "plausible": False,
            "params": {}, "error": str(error)}


def turbulence(model: Model, blks, channels, say) -> tuple[dict, Model | None]:
    """Turbulence on top of the step's model, by the filter-error method: the hold-out innovations
    take the place of a refit's residuals in the cost and the bootstrap. Consistent (the gust model,
    not a deterministic error, accounts for what the filter absorbs) when the step's hold-out
    residual is not a repeatable response to the inputs: input_driven_share below
    max_input_driven (statistics.input_driven_share)."""
    t0 = time.perf_counter()
    sig, tcfg = CONFIG["significance"], CONFIG["candidates"]["turbulence"]
    driven = model.input_driven
    if driven["share"] > tcfg["max_input_driven"]:   # it cannot be consistent: the filter is not run
        say(f"turbulence: {driven['share']:.2f} of the residual is a repeatable response to the inputs "
            f"(above {tcfg['max_input_driven']}): a deterministic error, not gusts; not judged")
        return {"effect": "turbulence", "holdout_cost": None, "step_shrink": 0.0, "significant": False,
                "consistent": False, "plausible": True, "input_driven_share": driven["share"],
                "skipped": f"input-driven share {driven['share']:.2f} above {tcfg['max_input_driven']}: "
                           f"the residual repeats with the inputs, so gusts cannot be its cause"}, None
    rng = np.random.default_rng([sig["seed"], ALL_EFFECTS.index("turbulence"), len(model.effects)])
    sensor_effects = measurement_effects(effect_specs(model.effects, model.fitted))
    try:
        runs, info, gusts = judge_turbulence(flight_of(model.effects, model.fitted), sensor_effects, model.train,
                                             model.holdout, channels, tcfg)
    except (RuntimeError, ValueError) as e:
        say(f"turbulence: filter error failed ({e}); not significant")
        return failed("turbulence", e), None
    new = Model(model.effects + ["turbulence"], model.fitted, model.std, model.records, runs, channels, gusts)
    J, J0 = st.cost(new.z), st.cost(model.z)
    lower = st.improvement_lower(blks, model.z, new.z, rng)
    significant = bool(1.0 - J / J0 >= sig["min_shrink"] and lower > 0.0)
    say(f"turbulence: hold-out cost {J:.4f}, step shrink {1.0 - J / J0:+.3f}, input-driven share of the residual "
        f"{driven['share']:.2f}, normalised innovation squared {info['normalised_innovation_squared']:.2f}: "
        f"{'significant' if significant else 'not significant'} ({time.perf_counter() - t0:.1f} s)")
    entry = {"effect": "turbulence", "holdout_cost": J, "step_shrink": 1.0 - J / J0,
             "significant": significant, "bootstrap_lower": lower, "consistent": True,
             "plausible": True, "input_driven_share": driven["share"],
             "method": "filter error: Dryden gusts through the flight dynamics linearised about trim, intensities "
                       "by maximum likelihood on the training residuals, hold-out one-step innovations",
             **info}
    return entry, new


def diagnosed_effects(path) -> tuple[list[Effect], dict, list[str]]:
    """verdict_effects of DIAGNOSIS.json (the file, or the diagnose output directory holding it), for
    ``alexcore fit --effects-from``. EffectError names the file and the field of a malformed report."""
    import json
    from pathlib import Path

    from ..mechanics.effects import EffectError
    file = Path(path)
    file = file / "diagnosis.json" if file.is_dir() else file
    try:
        return verdict_effects(json.loads(file.read_text(encoding="utf-8"))["verdict"], file)
    except OSError as e:
        raise EffectError(f"{file}: cannot read the diagnosis: {e.strerror or e}") from None
    except EffectError:
        raise
    except (ValueError, KeyError, TypeError) as e:   # malformed JSON, a missing or mistyped field
        raise EffectError(f"{file}: not a diagnosis.json (verdict.effects[].effect, .params.NAME.value): "
                          f"{type(e).__name__} {e}") from None


def verdict_effects(verdict: dict, source) -> tuple[list[Effect], dict, list[str]]:
    """What a verdict named, for a fit that carries it: its deterministic effects in selection order;
    their values as "effect.param" -> value (the fitted ones, and the ones the diagnosis holds
    fixed); and the names it skips: turbulence is process noise, which an output-error fit cannot
    carry. source names the verdict in errors."""
    from ..mechanics.effects import EffectError
    found = [(e["effect"], {f"{e['effect']}.{k}": float(p["value"]) for k, p in e["params"].items()})
             for e in verdict["effects"]]
    names = [n for n, _ in found if n != "turbulence"]
    unknown = [n for n in names if n not in CONFIG["candidates"]]
    if unknown:
        raise EffectError(f"{source}: verdict.effects names {', '.join(map(repr, unknown))}, not a candidate of the "
                          f"diagnosis (known: {', '.join(ALL_EFFECTS)})")
    values = _fixed(names)
    for n, v in found:
        if n in names:
            values.update(v)
    return effect_specs(names, values), values, [n for n, _ in found if n not in names]
