"""Flight-path reconstruction (data compatibility check) of a flight record.

An error-state extended Kalman filter driven by the IMU (strapdown), updated
by GPS position and velocity, AHRS attitude and the parafoil's flight
assumption (horizontal air-relative velocity along the heading), and a
Rauch-Tung-Striebel smoother; both run in the C++ core. This module turns a
record into the core's arrays and the result into biases, scale factors, wind,
reconstructed channels and innovation statistics. See docs/reconstruction.md.
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .. import _core
from ..config import settings
from .._core import ModelError
from ..atomic import atomic_outputs
from ..records.record import RecordError, read_record


# Core input name -> the record's columns, in the core's order.
CHANNELS = {
    "gyro": ("p", "q", "r"),
    "accel": ("ax", "ay", "az"),
    "attitude": ("phi", "theta", "psi"),
    "position": ("x_n", "y_e", "z_d"),
    "velocity": ("vn", "ve", "vd"),
}
ANGLES = ("phi", "theta", "psi")
IMU = CHANNELS["gyro"] + CHANNELS["accel"]
NAVIGATION = CHANNELS["attitude"] + CHANNELS["position"] + CHANNELS["velocity"]
PSEUDO = ("air_n", "air_e")  # the flight assumption's pseudo-measurement


# --- input ------------------------------------------------------------------

def _search_dirs() -> list[Path]:
    """$ALEXCORE_SHARED/flight-data/*/ when set: the installed package looks nowhere else."""
    shared = os.environ.get("ALEXCORE_SHARED")
    return sorted(p for p in (Path(shared) / "flight-data").glob("*") if p.is_dir()) if shared else []


def resolve_record(name: str | os.PathLike, data_dir: str | os.PathLike | None = None) -> Path:
    """The CSV of a record given as a path (with or without .csv) or a bare
    NAME looked up in data_dir, then in $ALEXCORE_SHARED/flight-data/*/."""
    p = Path(name)
    candidates = [p, p.with_name(p.name + ".csv")]
    if p.parent == Path("."):
        for d in ([Path(data_dir)] if data_dir else []) + _search_dirs():
            candidates += [d / p.name, d / (p.name + ".csv")]
    for c in candidates:
        if c.suffix == ".csv" and c.is_file():
            return c
    hint = "" if data_dir or os.environ.get("ALEXCORE_SHARED") else \
        "; give its directory (--data DIR, data_dir=) or set ALEXCORE_SHARED to the shared data"
    raise ModelError(f"flight record '{name}' not found (looked for {', '.join(str(c) for c in candidates)}){hint}")


def _numeric(frame: pd.DataFrame, columns, source: str) -> pd.DataFrame:
    out = {}
    for c in columns:
        col = frame[c]
        if not pd.api.types.is_numeric_dtype(col):
            text = col.astype(str).str.strip()
            missing = col.isna() | (text == "") | (text.str.lower() == "nan")
            values = pd.to_numeric(text.where(~missing, "nan"), errors="coerce")
            bad = values.isna() & ~missing
            if bad.any():
                row = int(np.flatnonzero(bad.to_numpy())[0])
                raise ModelError(f"{source}: column '{c}' data row {row + 1} is not a number: {text.iloc[row]!r}")
            out[c] = values.to_numpy(float)
        else:
            out[c] = col.to_numpy(float)
    return pd.DataFrame(out, index=frame.index)


def _measurements(frame: pd.DataFrame, meta: dict, source: str):
    needed = ("t",) + tuple(c for cols in CHANNELS.values() for c in cols)
    missing = [c for c in needed if c not in frame.columns]
    if missing:
        raise ModelError(f"{source}: missing column(s) {', '.join(missing)}")
    if len(frame) < 2:
        raise ModelError(f"{source}: needs at least 2 samples, has {len(frame)}")
    data = _numeric(frame, needed, source)
    t = data["t"].to_numpy()
    if not np.isfinite(t).all():
        raise ModelError(f"{source}: column 't' has missing or non-finite values (row {int(np.flatnonzero(~np.isfinite(t))[0]) + 1})")
    steps = np.diff(t)
    dt = 1.0 / float(meta["rate_hz"]) if meta.get("rate_hz") else float(np.median(steps))
    if not dt > 0 or np.abs(steps - dt).max() > 1e-3 * dt + 1e-9:
        k = int(np.argmax(np.abs(steps - dt)))
        raise ModelError(f"{source}: samples are not uniformly spaced at dt = {dt:g} s "
                         f"(t = {t[k]:g} -> {t[k + 1]:g} s at row {k + 1})")
    for c in needed[1:]:
        if np.isinf(data[c]).any():
            raise ModelError(f"{source}: column '{c}' has an infinite value")
    return t, dt, data


# --- options ----------------------------------------------------------------

def _flatten(table: dict) -> dict:
    flat = {}
    for k, v in table.items():
        flat.update(_flatten(v) if isinstance(v, dict) else {k: v})
    return flat


def reconstruction_options(noise_std: dict | None = None, **overrides) -> _core.ReconstructionOptions:
    """Options from data/reconstruction.toml, with the sensor noises of a
    record's `noise_std` and then keyword overrides (same names as the TOML)."""
    values = _flatten(settings("reconstruction"))
    for key, cols in CHANNELS.items():
        name = f"{key}_noise"
        values[name] = [float((noise_std or {}).get(c, d)) for c, d in zip(cols, values[name])]
    unknown = sorted(set(overrides) - set(values))
    if unknown:
        raise ModelError(f"unknown reconstruction option(s) {', '.join(unknown)} (known: {', '.join(sorted(values))})")
    values.update(overrides)
    options = _core.ReconstructionOptions()
    for k, v in values.items():
        setattr(options, k, np.asarray(v, float) if isinstance(v, (list, tuple, np.ndarray)) else v)
    return options


# --- result -----------------------------------------------------------------

@dataclass(frozen=True)
class Reconstruction:
    """A reconstructed flight path. Values with uncertainty are (value, std)."""
    name: str
    biases: dict              # "p".."az" -> (value, std), sensor units
    scale_factors: dict       # "p".."az" -> (value, std), measured = (1 + s) true + b; empty if not estimated
    wind: dict                # n, e, std_n, std_e [m/s], speed [m/s], from_deg (where it blows from)
    airspeed: dict            # mean, std, min, max of the smoothed V_a [m/s]
    heading_offset: dict      # mean, std, min, max [rad]
    channels: pd.DataFrame    # t, corrected p q r ax ay az, smoothed phi theta psi x_n y_e z_d vn ve vd
    states: pd.DataFrame      # t, every smoothed state and its std_<name>
    innovations: pd.DataFrame  # t, forward-pass innovations (NaN = not measured; gated ones included)
    innovation_stats: dict    # channel -> count (used), rejected (by the gate), mean, rms, predicted_rms, normalized_rms
    residuals: dict           # channel -> rms of (reconstructed - measured), noise_std
    correlations: dict        # "a/b" -> correlation of two constant states with |rho| >= 0.5 (mid-record)
    elapsed_s: float
    meta: dict = field(repr=False)            # the record's JSON
    record: pd.DataFrame = field(repr=False)  # the record's samples as given

    def report(self) -> dict:
        return {
            "record": self.name,
            "biases": {k: {"value": v, "std": s} for k, (v, s) in self.biases.items()},
            "scale_factors": {k: {"value": v, "std": s} for k, (v, s) in self.scale_factors.items()},
            "wind": self.wind,
            "airspeed": self.airspeed,
            "heading_offset": self.heading_offset,
            "innovations": self.innovation_stats,
            "residuals": self.residuals,
            "correlations": self.correlations,
            "elapsed_s": self.elapsed_s,
        }


def _wrap(a):
    return np.remainder(np.asarray(a) + np.pi, 2 * np.pi) - np.pi


def _summary(states: pd.DataFrame, name: str) -> dict:
    x = states[name]
    return {"mean": float(x.mean()), "std": float(np.sqrt(np.mean(states["std_" + name] ** 2))),
            "min": float(x.min()), "max": float(x.max())}


def _constant(states: pd.DataFrame, prefix: str, channels) -> dict:
    # Near-constant states: the smoothed value averaged over the record, and its typical sigma.
    return {c: (float(states[f"{prefix}_{c}"].mean()), float(np.sqrt(np.mean(states[f"std_{prefix}_{c}"] ** 2))))
            for c in channels if f"{prefix}_{c}" in states}


def reconstruct(record, options=None, *, noise_std: dict | None = None, rate_hz: float | None = None,
                data_dir=None) -> Reconstruction:
    """Reconstruct the flight path of `record`: a NAME or path of a record,
    a (DataFrame, meta) pair, or a DataFrame / dict of arrays with columns t,
    p q r, ax ay az, phi theta psi, x_n y_e z_d, vn ve vd. `options` is None
    (the defaults and the record's noise_std), a dict of option overrides, or
    a ReconstructionOptions. The input is never modified."""
    if isinstance(record, (str, os.PathLike)):
        path = resolve_record(record, data_dir)
        try:
            rec = read_record(path)
        except RecordError as e:
            raise ModelError(str(e)) from None
        frame, meta = rec.data, rec.meta
        name, source = path.stem, str(path)
    elif isinstance(record, tuple) and len(record) == 2:
        frame, meta = pd.DataFrame(record[0]), dict(record[1])
        name = source = str(meta.get("flight", "record"))
    elif isinstance(record, (pd.DataFrame, dict)):
        frame, meta = pd.DataFrame(record), {}
        name = source = "record"
    else:
        raise ModelError(f"reconstruct: expected a record name, path, (DataFrame, meta) or DataFrame, got {type(record).__name__}")
    if rate_hz is not None:
        meta = {**meta, "rate_hz": rate_hz}
    noise = {**meta.get("noise_std", {}), **(noise_std or {})}
    t, dt, data = _measurements(frame, meta, source)
    if isinstance(options, _core.ReconstructionOptions):
        opts = options
    else:
        opts = reconstruction_options(noise, **(options or {}))

    arrays = {k: data[list(cols)].to_numpy(float) for k, cols in CHANNELS.items()}
    t0 = time.perf_counter()
    r = _core.reconstruct_flight_path(dt, arrays["gyro"], arrays["accel"], arrays["attitude"],
                                      arrays["position"], arrays["velocity"], opts)
    elapsed = time.perf_counter() - t0

    states = pd.DataFrame(r.state, columns=r.state_names)
    std = pd.DataFrame(r.state_std, columns=["std_" + n for n in r.state_names])
    states = pd.concat([pd.DataFrame({"t": t}), states, std], axis=1)
    channels = pd.DataFrame({"t": t})
    for i, c in enumerate(CHANNELS["gyro"]):
        channels[c] = r.gyro[:, i]
    for i, c in enumerate(CHANNELS["accel"]):
        channels[c] = r.accel[:, i]
    for c in NAVIGATION:
        channels[c] = states[c]
    innovations = pd.concat([pd.DataFrame({"t": t}), pd.DataFrame(r.innovation, columns=r.innovation_names)], axis=1)

    stats = {}
    for i, c in enumerate(r.innovation_names):
        y, s, rejected = r.innovation[:, i], r.innovation_std[:, i], r.rejected[:, i] != 0
        ok = np.isfinite(y) & ~rejected
        stats[c] = {"count": int(ok.sum()), "rejected": int(rejected.sum()), "mean": float(np.mean(y[ok])) if ok.any() else math.nan,
                    "rms": float(np.sqrt(np.mean(y[ok] ** 2))) if ok.any() else math.nan,
                    "predicted_rms": float(np.sqrt(np.mean(s[ok] ** 2))) if ok.any() else math.nan,
                    "normalized_rms": float(np.sqrt(np.mean((y[ok] / s[ok]) ** 2))) if ok.any() else math.nan,
                    "pseudo": c in PSEUDO}
    residuals = {}
    for c in NAVIGATION:
        d = channels[c].to_numpy() - data[c].to_numpy()
        d = _wrap(d) if c in ANGLES else d
        ok = np.isfinite(d)
        residuals[c] = {"rms": float(np.sqrt(np.mean(d[ok] ** 2))) if ok.any() else math.nan,
                        "noise_std": float(noise[c]) if c in noise else None}

    # Which of the constant states the data cannot tell apart (e.g. az bias and az scale factor).
    names = list(r.state_names)
    const = [i for i, nm in enumerate(names) if nm.startswith(("bias_", "scale_", "wind_"))]
    cov = r.middle_cov[np.ix_(const, const)]
    rho = cov / np.sqrt(np.outer(np.diag(cov), np.diag(cov)))
    correlations = {f"{names[const[i]]}/{names[const[j]]}": float(rho[i, j])
                    for i in range(len(const)) for j in range(i + 1, len(const)) if abs(rho[i, j]) >= 0.5}
    wn, we = float(states["wind_n"].mean()), float(states["wind_e"].mean())
    wind = {"n": wn, "e": we,
            "std_n": float(np.sqrt(np.mean(states["std_wind_n"] ** 2))),
            "std_e": float(np.sqrt(np.mean(states["std_wind_e"] ** 2))),
            "speed": math.hypot(wn, we),
            # Meteorological convention: the direction the wind blows from, clockwise from north.
            "from_deg": math.degrees(math.atan2(-we, -wn)) % 360.0}
    return Reconstruction(
        name=name, biases=_constant(states, "bias", IMU), scale_factors=_constant(states, "scale", IMU),
        wind=wind, airspeed=_summary(states, "airspeed"), heading_offset=_summary(states, "heading_offset"),
        channels=channels, states=states, innovations=innovations, innovation_stats=stats,
        residuals=residuals, correlations=correlations, elapsed_s=elapsed, meta=meta, record=frame.copy())


# --- output -----------------------------------------------------------------

def write_reconstruction(result: Reconstruction, out_dir) -> dict:
    """Write NAME_reconstructed.csv/.json (the record with its IMU, attitude and
    GPS channels replaced by the reconstruction, same FORMAT), the report
    NAME_reconstruction.json and the plot NAME_reconstruction.png, as one
    whole-or-nothing group (atomic_outputs). Returns the paths by kind."""
    from ..reports.reconstruction import plot_reconstruction   # here: it imports this module
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = result.name
    paths = {"csv": out / f"{stem}_reconstructed.csv", "json": out / f"{stem}_reconstructed.json",
             "report": out / f"{stem}_reconstruction.json", "plot": out / f"{stem}_reconstruction.png"}

    frame = result.record.copy()
    for c in IMU + NAVIGATION:
        frame[c] = result.channels[c].to_numpy()
    meta = json.loads(json.dumps(result.meta))
    meta["flight"] = f"{stem}_reconstructed"
    noise = dict(meta.get("noise_std", {}))
    for c in NAVIGATION:  # the smoothed channels are known better than the sensors
        noise[c] = float(np.sqrt(np.mean(result.states["std_" + c] ** 2)))
    meta["noise_std"] = noise
    meta["notes"] = (meta.get("notes", "") + "; " if meta.get("notes") else "") + \
        "flight path reconstructed by alexcore (EKF + RTS): IMU corrected for the estimated biases, " \
        "attitude and GPS channels smoothed"
    measured = _numeric(result.record, list(IMU + NAVIGATION), result.name)

    with atomic_outputs(*paths.values()) as temps:   # the four files appear together or not at all
        tmp = dict(zip(paths, temps))
        frame.to_csv(tmp["csv"], index=False, float_format="%.9g", na_rep="")
        tmp["json"].write_text(json.dumps(meta, indent=1) + "\n")
        tmp["report"].write_text(json.dumps(result.report(), indent=1) + "\n")
        plot_reconstruction(result, measured.assign(t=result.channels["t"]), tmp["plot"])
    return paths
