"""The stepwise selection: from the baseline, every remaining candidate refitted on top of the
effects selected so far and judged on the hold-out records against the step's model; the best
significant and plausible one is added, until no step is significant or the remaining cost is at
the noise floor. Deterministic candidates go first; turbulence (process noise, judged by its
filter) only once none of them is significant. After it, the deterministic candidates that gusts
hid are judged again, by their hold-out residuals through its filter: a strong gust field can
drown a deterministic effect's improvement of the plain residuals, not of the innovations.
Afterwards every selected effect must explain most of the misfit in the channels it claimed at
its step and, while a gap remains, leave none there; else the selection ends before it and the
gap is reported as unexplained."""
from __future__ import annotations

import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ..fitting.flight_fit import _records, fit_records, simulate_records
from ..mechanics.effects import side_of
from ..mechanics.flight import Flight
from ..parallel import require_dask, worker_processes
from ..progress import say
from ..records.record import check_distinct
from . import candidates as cd
from . import statistics as st
from .channels import applicable, judged_channels
from .settings import ALL_EFFECTS, CONFIG


@dataclass
class Diagnosis:
    """The diagnosis: `report` is diagnosis.json; `series` the hold-out runs of the baseline and of
    each step's model, `channels` the judged channels (for the report's figures)."""
    report: dict
    series: dict
    channels: list[str]

    def to_json(self) -> str:
        return json.dumps(self.report, indent=1)


def _say(msg):
    say(f"[diagnose] {msg}")


@contextmanager
def _executor(scheduler, max_workers, n_tasks):
    """(a concurrent.futures executor, how many tasks it runs at once): the Dask cluster at the
    scheduler address, or a local pool of spawned processes (a child forked from a process that
    ran the C++ core's threads can deadlock)."""
    if scheduler:
        with require_dask().Client(scheduler) as client:
            yield client.get_executor(), max(1, min(sum(client.nthreads().values()), n_tasks))
    else:
        n = worker_processes(max_workers, n_tasks)
        spawn = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(n, mp_context=spawn, initializer=cd.start_worker) as pool:
            for _ in range(n):   # a no-op task each: the workers start and import now, beside the baseline fit
                pool.submit(int)
            yield pool, n


def _gap_entry(gap, channels) -> dict:
    entry = {"cost": gap["cost"], "noise_floor": gap["noise_floor"], "ratio": gap["ratio"],
             "ratio_lower": gap["ratio_lower"], "significant": gap["significant"],
             "channel_ratio": dict(zip(channels, map(float, gap["channel_ratio"])))}
    if "reference_ratios" in gap:
        entry["reference_ratios"] = gap["reference_ratios"]
    return entry


def _gap(blks, model: cd.Model, rng, pool) -> dict:
    """The model's remaining gap for the verdict (statistics.remaining_gap), with turbulence against
    the flights the model makes itself (flown on the pool's workers)."""
    return st.remaining_gap(blks, model.z, model.floors, rng,
                            None if model.gusts is None else (lambda: model.gap_reference(pool)))


def _claimed(before: cd.Model, after: cd.Model, channels) -> list[str]:
    """The channels a step claims to explain: those with the largest cost improvement, together
    claim_share of the step's whole improvement."""
    gain = np.nansum(np.vstack(before.z), axis=0) - np.nansum(np.vstack(after.z), axis=0)
    if gain.clip(min=0).sum() <= 0:
        return []
    order = np.argsort(-gain)
    share = np.cumsum(gain[order].clip(min=0)) / gain.clip(min=0).sum()
    n = int(np.searchsorted(share, CONFIG["attribution"]["claim_share"]) + 1)
    return [channels[j] for j in order[:n]]


def _excess(model: cd.Model, idx) -> float:
    """The model's hold-out misfit over its noise floor in the channels idx."""
    return sum(np.nansum(z[:, idx]) - np.nansum(f[:, idx]) for z, f in zip(model.z, st.floor_z(model.z, model.floors)))


def _explained(before: cd.Model, final: cd.Model, claimed, channels) -> float:
    """The share of the claimed channels' excess over the noise floor before the step that the
    final model removes."""
    idx = [channels.index(c) for c in claimed]
    b = _excess(before, idx)
    return float(1.0 - _excess(final, idx) / b) if b > 0 else 0.0


def _leaves_a_gap(model: cd.Model, claimed, blks, channels, rng) -> bool:
    """Does a significant gap remain in the claimed channels of the model?"""
    idx = [channels.index(c) for c in claimed]
    return bool(idx) and st.remaining_gap(blks, [z[:, idx] for z in model.z], [f[idx] for f in model.floors],
                                          rng)["significant"]


def _validate(steps, models, channels) -> int:
    """How many of the selected effects stand: each must remove at least min_explained of the
    excess in its claimed channels in the final model (turbulence is judged by its consistency)."""
    final = models[len(steps)]
    for k, step in enumerate(steps):
        if step["effect"] == "turbulence":
            step["claimed_channels"], step["explained"], step["stands"] = [], None, True
            continue
        claimed = _claimed(models[k], models[k + 1], channels)
        step["claimed_channels"] = claimed
        step["explained"] = _explained(models[k], final, claimed, channels)
        step["stands"] = bool(step["explained"] >= CONFIG["attribution"]["min_explained"])
    for k, step in enumerate(steps):
        if not step["stands"]:
            return k
    return len(steps)


def _baseline(train, holdout, channels, say) -> tuple[cd.Model, dict]:
    nominal = list(CONFIG["nominal_parameters"])
    say(f"baseline: fitting {', '.join(nominal)} to {len(train)} training record(s) on {len(channels)} channels")
    base = fit_records(train, params=nominal, channels=channels, max_iterations=CONFIG["max_iterations"],
                       iteration_budget=CONFIG["max_iterations"], progress=False, noise="record")
    model = cd.Model([], dict(base.fitted_values), {n: p.std for n, p in base.result.parameters.items()}, train,
                     simulate_records(Flight.build(), holdout, base.fitted_values, channels), channels)
    info = {"holdout_cost": st.cost(model.z), "train_cost": st.cost(st.z2(model.train, channels)),
            "channel_rms": {c: float(np.sqrt(np.nanmean(np.concatenate([(M - Y)[:, j] ** 2 for _, M, Y in model.holdout]))))
                            for j, c in enumerate(channels)},
            "parameters": {n: {"value": e.value, "std": e.std} for n, e in base.result.parameters.items()}}
    return model, info


def _longest_first(names, expected) -> list[str]:
    """The refits' submission order, longest expected first, so that the workers finish together:
    by `expected` (each candidate's refit time at the previous step); without one, the
    process-side candidates (their refits integrate the dynamics: 4-30 s on the dev pairs) before
    the measurement-side ones (2-5 s)."""
    return sorted(names, key=lambda n: (-expected.get(n, 0.0), side_of(n) == "measurement"))


def _step(k, model, names, expected, with_turbulence, pool, n_parallel, train, holdout, blks, channels, say):
    """One step's candidate entries (request order) and the models they would make."""
    n_threads = 1 if n_parallel > 1 else None   # one fit thread each when the fits share the cores
    futures = {pool.submit(cd.refit, name, model.effects, train, holdout, model.fitted, channels, n_threads): name
               for name in _longest_first(names, expected)}
    say(f"step {k}: {len(names)} candidate refit(s) on top of {', '.join(model.effects) or 'the baseline'}, "
        f"{n_parallel} at a time")
    entries, models = {}, {}
    try:
        if with_turbulence:   # the filter runs here while the workers refit
            entries["turbulence"], models["turbulence"] = cd.turbulence(model, blks, channels, say)
        for fut in as_completed(futures):
            name = futures[fut]
            try:
                out = fut.result()
            except Exception as e:   # a failed fit, a lost worker or process: this candidate only
                say(f"{name}: refit failed ({e}); not significant")
                entries[name], models[name] = cd.failed(name, e), None
                continue
            entries[name], models[name] = cd.judge(name, out, model, blks, channels)
            e = entries[name]
            say(f"{name}: hold-out cost {e['holdout_cost']:.4f}, step shrink {e['step_shrink']:+.3f}, "
                f"{'significant' if e['significant'] else 'not significant'}"
                f"{'' if e['plausible'] else ', implausible: ' + '; '.join(e['implausible'])} ({e['wall_s']:.1f} s)")
    finally:
        for fut in futures:   # on an error here, do not wait for the refits not yet started
            fut.cancel()
    order = names + (["turbulence"] if with_turbulence else [])
    return [entries[n] for n in order], models


def diagnose(train, holdout, effects=None, channels=None, progress=True, scheduler=None, max_workers=None,
             max_steps=None) -> Diagnosis:
    """Diagnose the gap between the model and the records (paths, stems or Records): the judged
    channels (default: diagnosis.toml's that every record carries with a noise_std), the candidate
    effects (default: all that those channels can see), refits in parallel on the Dask cluster at
    `scheduler` or in a local pool of max_workers processes (None: one per available core)."""
    say = _say if progress else (lambda m: None)
    t_start = time.perf_counter()
    train, holdout = _records(train), _records(holdout)
    check_distinct(train, holdout)
    channels = judged_channels(train, holdout, channels)
    names, skipped = applicable(ALL_EFFECTS if effects is None else list(effects), channels, train + holdout)
    for name, why in skipped.items():
        say(f"{name}: skipped ({why})")
    max_steps = CONFIG["stepwise"]["max_steps"] if max_steps is None else max_steps
    deterministic = [n for n in names if n != "turbulence"]
    with _executor(scheduler, max_workers, max(len(deterministic), 1)) as (pool, n_parallel):
        model, baseline = _baseline(train, holdout, channels, say)
        blks = st.blocks(model.holdout, channels)
        rng = np.random.default_rng([CONFIG["significance"]["seed"], 99])
        gap = _gap(blks, model, rng, pool)
        say(f"baseline hold-out cost {baseline['holdout_cost']:.4f} (1 = noise only), "
            f"{gap['ratio']:.3f} x the noise floor measured in the residuals")
        report = {"channels": channels, "skipped_candidates": skipped, "baseline": baseline,
                  "where": st.where(model.holdout, model.z, blks, channels),
                  "residuals": st.residual_character(model.holdout, channels),
                  "input_driven": model.input_driven,
                  "noise_floor": {"blocks": "maneuver segments" if all(r.maneuvers for r in holdout) else
                                  f"windows of {blks[0].t_end - blks[0].t_start:.1f} s" if blks else "none",
                                  "baseline_gap": _gap_entry(gap, channels)}}
        models, steps, first_step, refit_s = [model], [], None, {}
        for k in range(1, max_steps + 1):
            remaining = [n for n in deterministic if n not in model.effects]
            # Turbulence at step 1 beside the refits (the one-step ranking is complete), later only
            # when no deterministic candidate is admissible: its filter is the slowest judgement.
            with_turbulence = "turbulence" in names and k == 1
            entries, made = _step(k, model, remaining, refit_s, with_turbulence, pool, n_parallel, train, holdout,
                                  blks, channels, say)
            refit_s = {e["effect"]: e["wall_s"] for e in entries if e.get("wall_s")}
            if first_step is None:
                first_step = entries
            admissible = [e for e in entries if e["significant"] and e["plausible"] and e["effect"] != "turbulence"]
            if not admissible and "turbulence" in names and "turbulence" not in model.effects:
                if not with_turbulence:
                    entry, made["turbulence"] = cd.turbulence(model, blks, channels, say)
                    entries.append(entry)
                admissible = [e for e in entries if e["effect"] == "turbulence" and e["significant"]]
            if not admissible:
                break
            best = max(admissible, key=lambda e: e["step_shrink"])
            model = made[best["effect"]]
            models.append(model)
            # Against the noise floor alone: a deterministic effect beside turbulence is still sought
            # when the gust filter's innovations are no more coloured than its own flights'.
            gap = st.remaining_gap(blks, model.z, model.floors, rng)
            steps.append({"step": k, "effect": best["effect"], "step_shrink": best["step_shrink"],
                          "shrink": 1.0 - st.cost(model.z) / baseline["holdout_cost"],
                          "params": best["params"], "gap": _gap_entry(gap, channels),
                          "candidates": sorted(entries, key=lambda c: (not c["significant"], -(c["step_shrink"] or 0)))})
            say(f"step {k}: {best['effect']} selected (step shrink {best['step_shrink']:+.3f}, cumulative "
                f"{steps[-1]['shrink']:+.3f}); remaining {gap['ratio']:.3f} x the noise floor")
            if not gap["significant"]:
                break
        stand = _validate(steps, models, channels)
        reason = ("does not explain the misfit of the channels it claims ({}: {:.0f} % of their excess over the "
                  "noise floor removed)".format(", ".join(steps[stand]["claimed_channels"]),
                                                100 * (steps[stand]["explained"] or 0))
                  if stand < len(steps) else None)
        gap = _gap(blks, models[stand], rng, pool)
        if gap["significant"]:
            # A process-side gap remains: a measurement-side effect (camera, lens, IMU) may be soaking
            # up its slow part in the sensors it acts on, so it is not named.
            k = next((k for k in range(stand) if side_of(steps[k]["effect"]) == "measurement"), stand)
            if k < stand:
                stand, reason = k, ("a measurement-side effect, named only when no gap remains: a model error "
                                    "elsewhere can look like it in the sensors it acts on")
                gap = _gap(blks, models[stand], rng, pool)
        while gap["significant"] and "turbulence" not in models[stand].effects:
            # A gap remains: an effect still named must not leave a gap where it acts having removed only
            # part of the misfit there: it explains part of a misfit it does not cause. One that removed
            # nearly all of it (gap_explained) is the cause, modelled in another form than the truth's,
            # and stays named beside the unexplained remainder. (With turbulence the filter's innovations
            # are not at the noise floor anyway, so the test would not tell.)
            k = next((k for k in range(stand)
                      if _leaves_a_gap(models[stand], steps[k]["claimed_channels"], blks, channels, rng)
                      and _explained(models[k], models[stand], steps[k]["claimed_channels"], channels)
                      < CONFIG["attribution"]["gap_explained"]), None)
            if k is None:
                break
            stand, reason = k, (f"a gap remains in the channels it claims ({', '.join(steps[k]['claimed_channels'])}): "
                                "it explains only part of a misfit it does not cause")
            gap = _gap(blks, models[stand], rng, pool)
    final = models[stand]
    for step in steps[stand:]:
        step["rejected"] = reason if step is steps[stand] else "after a rejected step"
    selected = steps[:stand]
    unexplained = bool(gap["significant"] or stand < len(steps))
    report["candidates"] = sorted(first_step or [], key=lambda c: (not c["significant"], -(c["step_shrink"] or 0)))
    for c in report["candidates"]:
        c["shrink"] = c["step_shrink"]   # the one-step ranking against the baseline
    report["steps"] = steps
    report["verdict"] = {
        "effect": selected[0]["effect"] if selected else None,
        "shrink": 1.0 - st.cost(final.z) / baseline["holdout_cost"],
        "effects": [{"effect": s["effect"], "step_shrink": s["step_shrink"], "shrink": s["shrink"],
                     "params": s["params"]} for s in selected],
        "unexplained": unexplained, "remaining_cost": st.cost(final.z), "remaining_gap": _gap_entry(gap, channels)}
    if unexplained:
        report["verdict"]["where"] = st.where(final.holdout, final.z, blks, channels)
        report["verdict"]["residuals"] = st.residual_character(final.holdout, channels)
        report["verdict"]["input_driven"] = final.input_driven
    report["wall_s"] = time.perf_counter() - t_start
    series = {"baseline": models[0].holdout}
    for s, m in zip(steps, models[1:]):
        series[f"+ {s['effect']}"] = m.holdout
    v = report["verdict"]
    say(f"verdict: {', '.join(e['effect'] for e in v['effects']) or 'none'}"
        f"{' (a gap remains unexplained)' if unexplained else ''} ({report['wall_s']:.0f} s)")
    return Diagnosis(report, series, channels)
