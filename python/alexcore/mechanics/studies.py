"""The paper's section-10 studies on the standard actuator input (``alexcore study``):

* switches: each branch of the model switched off in turn, its share of the relative yaw psi_rel
  (the paper's Fig. 12);
* doubling: each lateral and main longitudinal parameter doubled in turn, the change of the
  relative-motion response, ranked;
* rigid: the rigid system against the flexible one, capsule heading-rate overshoot and settling.

Every study flies the card of data/studies.toml (default: the idealised standard input) with
alexcore.mechanics.flight.Flight, in parallel worker processes (each builds its own Flight: the C++ system
stays in its process). The definitions of the measures are in docs/studies.md.
"""
from __future__ import annotations

import io
import math
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..atomic import atomic_outputs
from ..config import settings
from ..interrupts import ignore_sigint
from ..parallel import worker_processes
from ..records.cards import load_card

STUDIES = ("switches", "doubling", "rigid")
NOMINAL = "nominal"
RIGID = "rigid"


@dataclass
class Run:
    """One study flight: relative motion from its own trim, capsule heading and heading rate."""
    label: str
    t: np.ndarray
    channels: dict          # psi_rel [rad], ym, xm [m]: change from the value at t = 0
    heading: np.ndarray     # capsule heading change from t = 0 [rad], unwrapped
    heading_rate: np.ndarray  # d heading / dt [rad/s]
    elapsed_s: float
    error: str | None = None


def relative_motion_of(description, q: np.ndarray) -> dict:
    """xm, ym, psi_rel as p_rel = R_cap^T (p_canopy_cg - p_capsule), R_rel = R_cap^T R_canopy (the sheet's
    section 4, without the trim offset), for each row of q. Coordinates of the rigid (locked) system,
    which has no relative motion, give zeros."""
    from .. import _core
    model = description.model
    q = np.asarray(q, float)
    out = {name: np.zeros(len(q)) for name in ("xm", "ym", "psi_rel")}
    if q.shape[1] != model.nq:
        return out
    data = _core.Data(model)
    cap = model.body_index("capsule")
    site = description.tree.sites["canopy_cg"]
    canopy = model.body_index(site.body)
    for k in range(len(q)):
        _core.forward_kinematics(model, data, q[k], None, None)
        R_cap, p_cap = data.oMi[cap]
        p_rel = R_cap.T @ (_core.point_position(data, canopy, site.p) - p_cap)
        R_rel = R_cap.T @ data.oMi[canopy][0]
        out["xm"][k], out["ym"][k] = p_rel[0], p_rel[1]
        out["psi_rel"][k] = math.atan2(R_rel[1, 0], R_rel[0, 0])
    return out


def fly(job: dict) -> Run:
    """One study flight (runs in a worker process): Flight.build with the job's overrides, trim,
    the card's strokes. A failure (no trim, a diverging flight) comes back as Run.error."""
    from .flight import Flight, heading_of
    started = time.perf_counter()
    card = load_card(job["card"])
    t = np.arange(int(round(card.duration_s * settings("studies")["rate_hz"])) + 1) / settings("studies")["rate_hz"]
    dl, dr = card.inputs(t)
    try:
        flight = Flight.build(params=job["params"], rigid=job["rigid"])
        trim = flight.trim(delta_l=float(dl[0]), delta_r=float(dr[0]))
        traj = flight.simulate(t, dl, dr, x0=trim, seed=0)
        rel = relative_motion_of(flight.description, traj.q)
        psi = heading_of(traj.q)
    except (ValueError, RuntimeError) as e:   # ModelError, SimulationError
        nan = np.full(t.size, np.nan)
        return Run(job["label"], t, {c: nan for c in settings("studies")["channels"]}, nan, nan,
                   time.perf_counter() - started, f"{type(e).__name__}: {e}")
    heading = np.unwrap(psi) - psi[0]
    channels = {c: rel[c] - rel[c][0] for c in settings("studies")["channels"]}
    return Run(job["label"], np.asarray(traj.t), channels, heading, np.gradient(heading, np.asarray(traj.t)),
               time.perf_counter() - started)


def run_flights(jobs: list[dict], workers: int | None = None, progress=None) -> dict[str, Run]:
    """Fly the jobs in `workers` processes (None: one per core this process may use; spawned:
    each imports alexcore and builds its own Flight)."""
    workers = worker_processes(workers, len(jobs))
    say = progress or (lambda message: None)
    runs: dict[str, Run] = {}
    started = time.perf_counter()
    if workers <= 1:
        for k, job in enumerate(jobs):
            runs[job["label"]] = r = fly(job)
            say(f"[{k + 1}/{len(jobs)}] {r.label}: {r.error or 'ok'} ({r.elapsed_s:.1f} s)")
        return runs
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                             initializer=ignore_sigint) as pool:
        futures = {pool.submit(fly, job): job["label"] for job in jobs}
        for k, fut in enumerate(as_completed(futures)):
            runs[futures[fut]] = r = fut.result()
            say(f"[{k + 1}/{len(jobs)}] {r.label}: {r.error or 'ok'} ({r.elapsed_s:.1f} s, "
                f"{time.perf_counter() - started:.0f} s elapsed)")
    return runs


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _job(label, params=None, rigid=False, card=None):
    return {"label": label, "params": params or {}, "rigid": rigid, "card": card or settings("studies")["card"]}


def switch_names(parameters: dict) -> list[str]:
    names = settings("studies")["switches"]["names"]
    missing = [n for n in names if n not in parameters]
    if missing:
        known = [n for n in parameters if n.startswith("sw_")]
        raise ValueError(f"studies.toml: switches {', '.join(missing)} are not Flight parameters "
                         f"(switches known: {', '.join(known) or 'none'})")
    return names


def doubling_names(parameters: dict, lateral: list[str]) -> list[str]:
    """The parameters to double: lateral then longitudinal, those that exist and are non-zero
    (doubling 0 changes nothing)."""
    names = list(dict.fromkeys([*lateral, *settings("studies")["doubling"]["longitudinal"]]))
    missing = [n for n in names if n not in parameters]
    if missing:
        raise ValueError(f"studies.toml: doubling names unknown parameter(s) {', '.join(missing)}")
    return [n for n in names if parameters[n] != 0.0]


def study_jobs(which: list[str], parameters: dict, lateral: list[str]) -> list[dict]:
    """The flights the chosen studies need; the nominal flight is shared."""
    jobs = [_job(NOMINAL)]
    if "switches" in which:
        jobs += [_job(f"without {n}", {n: 0.0}) for n in switch_names(parameters)]
    if "doubling" in which:
        jobs += [_job(f"2x {n}", {n: 2.0 * parameters[n]}) for n in doubling_names(parameters, lateral)]
    if "rigid" in which:
        jobs.append(_job(RIGID, rigid=True))
    return jobs


def switch_table(runs: dict[str, Run], names: list[str]) -> pd.DataFrame:
    """Per switch: contribution c = psi_rel(nominal) - psi_rel(without it); share = RMS(c) / RMS(psi_rel
    nominal); normalised share = RMS(c) / sum over switches of RMS(c); peaks in deg."""
    nom = runs[NOMINAL].channels["psi_rel"]
    rows = []
    for n in names:
        r = runs[f"without {n}"]
        c = nom - r.channels["psi_rel"]
        rows.append({"switch": n, "rms_without_deg": math.degrees(_rms(r.channels["psi_rel"])),
                     "peak_without_deg": math.degrees(float(np.max(np.abs(r.channels["psi_rel"])))),
                     "rms_contribution_deg": math.degrees(_rms(c)),
                     "peak_contribution_deg": math.degrees(float(np.max(np.abs(c)))),
                     "share": _rms(c) / _rms(nom), "error": r.error or ""})
    table = pd.DataFrame(rows)
    table.insert(6, "share_normalised", table["rms_contribution_deg"] / table["rms_contribution_deg"].sum())
    nominal_row = {"switch": "(nominal)", "rms_without_deg": math.degrees(_rms(nom)),
                   "peak_without_deg": math.degrees(float(np.max(np.abs(nom)))), "error": runs[NOMINAL].error or ""}
    return pd.concat([pd.DataFrame([nominal_row]), table], ignore_index=True)[table.columns]


def doubling_table(runs: dict[str, Run], parameters: dict, names: list[str]) -> pd.DataFrame:
    """Per parameter: change of each channel = RMS(y_doubled - y_nominal) / RMS(y_nominal); score = the
    mean over the channels; ranked by score, largest first."""
    nom = runs[NOMINAL].channels
    rows = []
    for n in names:
        r = runs[f"2x {n}"]
        row = {"parameter": n, "nominal": parameters[n]}
        for c in settings("studies")["channels"]:
            row[f"d_{c}"] = _rms(r.channels[c] - nom[c]) / _rms(nom[c])
        row["score"] = float(np.mean([row[f"d_{c}"] for c in settings("studies")["channels"]]))
        row["error"] = r.error or ""
        rows.append(row)
    table = pd.DataFrame(rows).sort_values("score", ascending=False, na_position="last", kind="stable")
    table.insert(0, "rank", np.arange(1, len(table) + 1))
    return table.reset_index(drop=True)


def _pulse_times(card) -> tuple[float, float, float]:
    """(start, end of the hold, end of the release) of the card's pulse (or its first non-trim segment)."""
    seg = next(s for s in card.segments if s.kind != "trim")
    if seg.kind == "pulse":
        ramp, hold = seg.params["ramp_s"], seg.params["hold_s"]
        return seg.t_start, seg.t_start + ramp + hold, seg.t_start + 2 * ramp + hold
    return seg.t_start, seg.t_end, seg.t_end


def rigid_table(runs: dict[str, Run], card) -> pd.DataFrame:
    """Capsule heading rate r of the flexible and the rigid system: peak, steady turn rate (mean over
    the second half of the hold), overshoot = peak / steady - 1, steadiness = std of r over the second
    half of the hold, settling time after the release (|r - r_end| stays within settle_band x peak),
    heading change at the end."""
    on, hold_end, off = _pulse_times(card)
    band = settings("studies")["rigid"]["settle_band"]
    rows = []
    for label, model in ((NOMINAL, "flexible"), (RIGID, "rigid")):
        r = runs[label]
        t, rate = r.t, r.heading_rate
        late_hold = (t >= 0.5 * (on + hold_end)) & (t <= hold_end)
        steady = float(np.mean(rate[late_hold])) if late_hold.any() else math.nan
        peak = float(rate[np.nanargmax(np.abs(rate))]) if np.isfinite(rate).any() else math.nan
        outside = np.flatnonzero((t >= off) & (np.abs(rate - rate[-1]) > band * abs(peak)))
        settle = float(t[outside[-1]] - off) if outside.size else 0.0
        rows.append({"model": model, "peak_rate_deg_s": math.degrees(peak), "steady_rate_deg_s": math.degrees(steady),
                     "overshoot": abs(peak) / abs(steady) - 1.0 if steady else math.nan,
                     "steadiness_deg_s": math.degrees(float(np.std(rate[late_hold]))) if late_hold.any() else math.nan,
                     "settling_s": settle if np.isfinite(peak) else math.nan,
                     "heading_change_deg": math.degrees(float(r.heading[-1])),
                     "rms_psi_rel_deg": math.degrees(_rms(r.channels["psi_rel"])), "error": r.error or ""})
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------------
# output

def markdown(table: pd.DataFrame) -> str:
    """A pipe table; numbers with 4 significant digits."""
    def cell(v):
        if isinstance(v, (float, np.floating)):
            return "" if math.isnan(v) else f"{v:.4g}"
        return str(v)
    head = "| " + " | ".join(table.columns) + " |"
    rule = "| " + " | ".join("---" for _ in table.columns) + " |"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in table.itertuples(index=False)]
    return "\n".join([head, rule, *body]) + "\n"


def _write_table(table: pd.DataFrame, out: Path, stem: str) -> list[Path]:
    paths = [out / f"{stem}.csv", out / f"{stem}.md"]
    buf = io.StringIO()
    table.to_csv(buf, index=False)
    with atomic_outputs(*paths) as (tmp_csv, tmp_md):
        tmp_csv.write_text(buf.getvalue(), encoding="utf-8")
        tmp_md.write_text(markdown(table), encoding="utf-8")
    return paths


def run_study(which: str | list[str], out_dir, workers: int | None = None, progress=None) -> dict[str, pd.DataFrame]:
    """Run the studies ("switches", "doubling", "rigid" or "all"), write DIR/<study>.png, .csv, .md;
    return the tables by study."""
    which = list(STUDIES) if which == "all" else [which] if isinstance(which, str) else list(which)
    unknown = [w for w in which if w not in STUDIES]
    if unknown:
        raise ValueError(f"unknown study {', '.join(map(repr, unknown))} (known: {', '.join(STUDIES)}, all)")
    from ..reports.studies import plot_doubling, plot_rigid, plot_switches   # here: they import this module
    from .flight import Flight
    say = progress or (lambda message: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    nominal = Flight.build()
    parameters, lateral = dict(nominal.parameters), list(nominal.lateral_parameters)
    jobs = study_jobs(which, parameters, lateral)
    workers = worker_processes(workers, len(jobs))
    say(f"study {', '.join(which)}: {len(jobs)} flights of card '{settings('studies')['card']}' on {workers} worker(s)")
    runs = run_flights(jobs, workers, say)
    if runs[NOMINAL].error:
        raise RuntimeError(f"study: the nominal flight failed: {runs[NOMINAL].error}")
    tables = {}
    if "switches" in which:
        tables["switches"] = table = switch_table(runs, switch_names(parameters))
        plot_switches(runs, table, out / "switches.png")
    if "doubling" in which:
        tables["doubling"] = table = doubling_table(runs, parameters, doubling_names(parameters, lateral))
        plot_doubling(table, out / "doubling.png")
    if "rigid" in which:
        tables["rigid"] = table = rigid_table(runs, load_card(settings("studies")["card"]))
        plot_rigid(runs, out / "rigid.png")
    for name, table in tables.items():
        _write_table(table, out, name)
        say(f"study: wrote {out / name}.png, .csv, .md")
    return tables

