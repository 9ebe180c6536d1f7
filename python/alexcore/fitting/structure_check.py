"""Model-structure check of a fit: which parameter outside the fitted set, freed one at a time,
absorbs the misfit. When estimates are biased although the fit is good, a structural difference
between the model and the aircraft moves them along the weak directions of the information
matrix; freeing the parameter that carries the difference lowers the cost by much more than
chance allows (likelihood ratio, chi-square with one degree of freedom) and moves the fitted
parameters back. The check names the candidates that do, not the cause: a parameter can stand in
for a difference elsewhere with the same signature (docs/estimation.md)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..config import settings
from ..progress import say as progress_line
from .flight_fit import FlightFit, _records, fit_records


@dataclass
class StructureCheck:
    base: FlightFit                                  # the fit of the requested parameters alone
    steps: list = field(default_factory=list)        # per step: candidate dicts, the largest likelihood ratio first
    selected: list = field(default_factory=list)     # the significant candidates, in the order freed
    final: FlightFit | None = None                   # the fit with the selected candidates freed too

    @property
    def candidates(self) -> list[dict]:
        """The first step's ranking: each candidate freed alone beside the requested parameters."""
        return self.steps[0] if self.steps else []

    def to_json(self) -> dict:
        final = self.final or self.base
        return {"fitted": self.base.parameters, "cost": float(self.base.result.cost),
                "likelihood_ratio_threshold": settings("fitting")["structure_check"]["likelihood_ratio_threshold"],
                "selected": self.selected, "steps": self.steps,
                "final": {n: {"value": e.value, "std": e.std} for n, e in final.result.parameters.items()}}

    def __str__(self):
        lines = [f"model-structure check beside {len(self.base.parameters)} fitted parameters "
                 f"(base cost {self.base.result.cost:.6g})"]
        for k, ranking in enumerate(self.steps, 1):
            lines.append(f"step {k}: {'candidate':<18}{'LR':>10}{'nominal':>11}{'estimate':>11}{'std':>10}"
                         f"{'shift rms':>11}")
            for c in ranking:
                lines.append(f"        {c['name']:<18}{c['likelihood_ratio']:>10.1f}{c['nominal']:>11.4g}"
                             f"{c['value']:>11.4g}{c['std']:>10.3g}{c['shift_rms']:>11.2f}"
                             f"{'  significant' if c['significant'] else ''}")
        lines.append("absorbs the misfit: " + (", ".join(self.selected) if self.selected else
                                               "no candidate (the structure error, if any, lies elsewhere)"))
        return "\n".join(lines)


def _free_each(recs, fitted, base, names, nominal, channels, effects, start, n_threads, say, step):
    """Each candidate freed beside `fitted`, from the base fit's values (and the values `start` sets
    in the model, e.g. effects carried from a diagnosis): (ranking, fits by name)."""
    ranking, fits, cfg = [], {}, settings("fitting")["structure_check"]
    for k, name in enumerate(names, 1):
        bounds = {name: (0.0, None)} if name in cfg["nonnegative"] else None   # no negative damping
        fit = fit_records(recs, params=fitted + [name], channels=channels, effects=effects, progress=False,
                          start={**(start or {}), **base.fitted_values}, bounds=bounds, n_threads=n_threads)
        ps, bs = fit.result.parameters, base.result.parameters
        shift = np.array([(ps[n].value - bs[n].value) / bs[n].std for n in fitted])
        lr = 2.0 * (base.result.cost - fit.result.cost)
        e = ps[name]
        ranking.append({"name": name, "likelihood_ratio": float(lr),
                        "significant": bool(lr > cfg["likelihood_ratio_threshold"]),
                        "nominal": float(nominal.get(name, math.nan)), "value": e.value, "std": e.std,
                        "shift_rms": float(np.sqrt(np.mean(shift ** 2))),
                        "shift": {n: float(x) for n, x in zip(fitted, shift)},
                        "fitted": {n: ps[n].value for n in fitted}})
        fits[name] = fit
        say(f"[structure] step {step}, {k}/{len(names)} {name}: likelihood ratio {lr:.1f}, {name} = {e.value:.4g} "
            f"(nominal {ranking[-1]['nominal']:.4g}), the others moved {ranking[-1]['shift_rms']:.2f} std rms")
    ranking.sort(key=lambda c: -c["likelihood_ratio"])
    return ranking, fits


def check_structure(records, params="lateral", candidates=None, channels=None, effects=(), start=None,
                    max_steps: int | None = None, n_threads=None, progress=True) -> StructureCheck:
    """Fit params; then free each candidate (default: data/fitting.toml's [structure_check]
    list, less the fitted ones) beside them, from the fit's values, and rank the candidates by
    the likelihood ratio 2 (L_without - L_with). Stepwise: the most significant candidate joins
    the fitted set and the others are freed again, until none is significant or max_steps."""
    from ..mechanics.flight import Flight
    say = progress_line if progress else (lambda m: None)
    cfg = settings("fitting")["structure_check"]
    nominal = dict(Flight.build(effects=[]).parameters)
    unknown = [c for c in (candidates or []) if c not in nominal]
    if unknown:
        raise ValueError(f"structure-check candidate(s) {', '.join(map(repr, unknown))} are not model parameters")
    recs = _records(records)
    base = fit_records(recs, params=params, channels=channels, effects=effects, start=start, progress=False,
                       n_threads=n_threads)
    fitted = list(base.parameters)
    names = [c for c in (candidates or cfg["candidates"]) if c not in fitted]
    say(f"[structure] base fit of {len(fitted)} parameters: cost {base.result.cost:.6g}")
    check = StructureCheck(base)
    current = base
    for step in range(1, int(max_steps or cfg["max_steps"]) + 1):
        left = [n for n in names if n not in check.selected]
        if not left:
            break
        ranking, fits = _free_each(recs, fitted + check.selected, current, left, nominal, channels, effects,
                                   start, n_threads, say, step)
        check.steps.append(ranking)
        if not ranking[0]["significant"]:
            break
        check.selected.append(ranking[0]["name"])
        current = fits[ranking[0]["name"]]
    check.final = current
    return check
