"""One candidate of one step: its effect switched on on top of the effects selected so far, the
parameters of all of them and the nominal ones refitted on the training records, the hold-out
records flown; then judged against the step's model on the hold-out records only. Turbulence, process
noise, is judged instead by the filter-error method (turbulence.py) about the step's model; once it
is selected, the candidates after it are judged by their hold-out residuals filtered as its own
were (the gusts' filter of the step)."""
from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..fitting.flight_fit import SENSOR_PARAMETERS, fit_records, simulate_records
from ..mechanics.effects import Effect, registry
from ..mechanics.flight import Flight
from . import statistics as st
from .settings import ALL_EFFECTS, CONFIG
from .turbulence import GustFilter, judge_turbulence


@dataclass
class Model:
    """The model of one step: the effects selected so far, every fitted value and its std, and the
    training and hold-out runs [(record, measured, simulated)] it gives; with turbulence among the
    effects, the hold-out runs are its filter's one-step predictions and `gusts` that filter."""
    effects: list[str]
    fitted: dict
    std: dict
    train: list
    holdout: list
    channels: list
    gusts: GustFilter | None = None

    def __post_init__(self):
        self.z = st.z2(self.holdout, self.channels)
        self.floors = st.noise_floor(self.holdout, self.channels)   # the white part of what this model leaves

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


def refit(name, model_effects, train, holdout, start, channels, n_threads):
    """Worker: candidate `name` on top of `model_effects`, all their parameters and the nominal ones
    fitted from `start` (the step's values). Top level with picklable arguments (local pool or Dask)."""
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
    fit = fit_records(train, params=params, channels=channels, effects=specs,
                      start={**_fixed(effects), **first, **start}, bounds=bounds,
                      max_iterations=CONFIG["max_iterations"], progress=False, noise="record", n_threads=n_threads)
    flight = flight_of(effects)
    fitted = fit.fitted_values
    return {"fitted": fitted, "std": {n: p.std for n, p in fit.result.parameters.items()},
            "holdout": [Y for _, _, Y in simulate_records(flight, holdout, fitted, channels, specs)],
            "train": [Y for _, _, Y in simulate_records(flight, train, fitted, channels, specs)],
            "wall_s": time.perf_counter() - t0}


def implausible(name, fitted, std) -> list[str]:
    """The candidate's fitted parameters outside their plausible range (effects.toml's, or the
    candidate's `plausible` in diagnosis.toml), widened by range_widening of its width and by
    range_std standard deviations; for magnitude ranges only the upper end counts (a small bias is
    a small effect, not an implausible one)."""
    cfg = CONFIG["attribution"]
    out = []
    for key in CONFIG["candidates"][name]["params"]:
        effect, p = key.split(".", 1)
        spec = registry()[effect]["params"].get(p, {})
        lo, hi = CONFIG["candidates"][name].get("plausible", {}).get(key, spec.get("range", (-np.inf, np.inf)))
        pad = cfg["range_widening"] * (hi - lo) + cfg["range_std"] * min(std.get(key, 0.0), abs(hi - lo))
        v = fitted[key]
        if spec.get("magnitude"):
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
    train = [(rec, M, Y) for (rec, M, _), Y in zip(model.train, out["train"])]
    new = Model(model.effects + [name], out["fitted"], out["std"], train, runs, channels, model.gusts)
    z = new.z
    J, J0 = st.cost(z), st.cost(model.z)
    rng = np.random.default_rng([sig["seed"], ALL_EFFECTS.index(name), len(model.effects)])
    lower = st.improvement_lower(blks, model.z, z, rng)
    fitted = out["fitted"]
    bad = implausible(name, fitted, out["std"])
    entry = {
        "effect": name, "holdout_cost": J, "step_shrink": 1.0 - J / J0,
        "significant": bool(1.0 - J / J0 >= sig["min_shrink"] and lower > 0.0), "bootstrap_lower": lower,
        "plausible": not bad, "implausible": bad,
        "params": {k.split(".", 1)[1]: {"value": fitted[k], "std": out["std"][k]}
                   for k in CONFIG["candidates"][name]["params"]},
        "masking_sigma": {n: (fitted[n] - model.fitted[n]) / max(model.std.get(n, 0.0), 1e-300)
                          for n in CONFIG["nominal_parameters"]},
        "channel_step_shrink": dict(zip(channels, map(float, 1.0 - st.channel_costs(z) / st.channel_costs(model.z)))),
        "wall_s": out["wall_s"]}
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
    sensor_effects = [e for e in effect_specs(model.effects, model.fitted) if e.side == "measurement"]
    try:
        runs, info, gusts = judge_turbulence(flight_of(model.effects, model.fitted), sensor_effects, model.train,
                                             model.holdout, channels, tcfg)
    except (RuntimeError, ValueError) as e:
        say(f"turbulence: filter error failed ({e}); not significant")
        return failed("turbulence", e), None
    new = Model(model.effects + ["turbulence"], model.fitted, model.std, model.train, runs, channels, gusts)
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
