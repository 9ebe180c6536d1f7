"""Synthetic sensor records of the flying ALEX: the C++ measurement model
(``_core.measure_trajectory``, noise-free, usable in the fit loop) plus the
noise, the sample rates and the video dropouts of a record. Definitions and
choices: docs/sensors.md; defaults: data/sensors.toml.

    meta = ac.record_meta_template()
    df = ac.sensor_table(desc, t, q, v, vdot, meta, effects=[{"name": "imu_bias"}], seed=7)
    df.insert(1, "delta_l", ...); df.insert(2, "delta_r", ...)
    rec = ac.Record(df, {**meta, "flight": "sim01"})
"""
from __future__ import annotations

import copy

import numpy as np
import pandas as pd

from .. import _core
from .._core import ModelError
from ..config import settings
from ..mechanics.effects import EffectError, measurement_effects
from ..mechanics.model import ModelDescription, _Resolver
from ..reconstruction.camera import Camera, markers_from_record_meta, rotation_rpy, trim_offset

SENSOR_CHANNELS: tuple[str, ...] = tuple(_core.sensor_channel_names())
_WRAPPED = tuple(_core.wrapped_angle_channels())   # angles in (-pi, pi]


def record_meta_template() -> dict:
    """The sensor part of a record's JSON (format, rates, noise_std, camera, markers): a fresh copy."""
    return copy.deepcopy(settings("sensors")["meta"])


def meta_for_channels(record_meta: dict, channels) -> dict:
    """A record's JSON for the sensor model of `channels`: a record without video (no camera or
    marker layout) gets the built-in camera when no video channel is among them, since the sensor
    model always has a camera; its channels are then never read."""
    video = set(settings("sensors")["dropouts"]["channels"])
    if set(channels) & video or (isinstance(record_meta.get("camera"), dict) and record_meta.get("markers_canopy_m")):
        return record_meta
    template = settings("sensors")["meta"]
    return {**record_meta, "camera": copy.deepcopy(template["camera"]),
            "markers_canopy_m": copy.deepcopy(template["markers_canopy_m"])}


def sensor_config(desc, record_meta: dict, effects=(), gps_origin=(0.0, 0.0, 0.0)) -> _core.SensorConfig:
    """The C++ SensorConfig of a model (ModelDescription or SystemDescription), a record's JSON
    meta (camera, markers: the calibrated values) and the measurement effects among ``effects``
    (as parse_effects; process effects are passed by). A bad effect raises ModelError."""
    tree: ModelDescription = getattr(desc, "tree", desc)
    names = settings("sensors")["bodies"]
    cfg = _core.SensorConfig()
    cfg.capsule = tree.model.body_index(names["capsule"])
    cfg.canopy = tree.model.body_index(names["canopy"])
    site = tree.site(names["canopy_cg_site"])
    if site.body != names["canopy"]:
        raise ModelError(f"{tree.source}: site '{site.name}' must be on body '{names['canopy']}', not '{site.body}'")
    cfg.canopy_cg = site.p
    frames = _Resolver(tree.raw.get("frames", {}), tree.source).frames
    if names["canopy_frame"] not in frames:
        raise ModelError(f"{tree.source}: no design frame '{names['canopy_frame']}' (the canopy axes)")
    cfg.canopy_axes = tree.design_frames[names["canopy"]][0].T @ frames[names["canopy_frame"]][0]
    cfg.markers = markers_from_record_meta(record_meta)
    calibrated = Camera.from_record_meta(record_meta).core
    true = Camera.from_record_meta(record_meta).core
    try:
        fx = {e.name: e.params for e in measurement_effects(effects)}
    except EffectError as err:   # the sensor model's one error type
        raise ModelError(str(err)) from None
    if "camera_misalignment" in fx:
        e = fx["camera_misalignment"]
        true.R = calibrated.R @ rotation_rpy(*np.radians([e["droll_deg"], e["dpitch_deg"], e["dyaw_deg"]]))
    if "lens_distortion" in fx:
        true.k1, true.k2 = fx["lens_distortion"]["k1"], fx["lens_distortion"]["k2"]
    if "imu_bias" in fx:
        e = fx["imu_bias"]
        cfg.gyro_bias = np.array([e["gyro_x"], e["gyro_y"], e["gyro_z"]])
        cfg.accel_bias = np.array([e["accel_x"], e["accel_y"], e["accel_z"]])
    cfg.camera, cfg.camera_true = calibrated, true
    cfg.xm_ref, cfg.ym_ref = trim_offset()
    cfg.gps_origin = np.asarray(gps_origin, float)
    _core.check_sensor_config(tree.model, cfg)
    return cfg


def measure_trajectory(desc, q, v, vdot, record_meta: dict, effects=(), gps_origin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Noise-free measurements (N x 26, columns SENSOR_CHANNELS) of a trajectory."""
    cfg = sensor_config(desc, record_meta, effects, gps_origin)
    tree = getattr(desc, "tree", desc)
    return _core.measure_trajectory(tree.model, cfg, *(np.atleast_2d(np.asarray(a, float)) for a in (q, v, vdot)))


def video_dropouts(duration_s: float, rng: np.random.Generator) -> list[tuple[float, float]]:
    """Dropout intervals [start, end) in record time: a count per data/sensors.toml [dropouts],
    one in each of that many equal slots of the record."""
    d = settings("sensors")["dropouts"]
    scale = duration_s / d["per_seconds"]
    lo, hi = round(d["min_count"] * scale), round(d["max_count"] * scale)
    n = int(rng.integers(lo, hi + 1)) if hi > 0 else 0
    out = []
    for k in range(n):
        slot0, slot = k * duration_s / n, duration_s / n
        length = min(float(rng.uniform(d["min_s"], d["max_s"])), slot)
        start = slot0 + float(rng.uniform(0.0, slot - length))
        out.append((start, start + length))
    return out


def sensor_table(desc, traj_t, q, v, vdot, record_meta: dict, effects=(), seed: int = 0,
                 gps_origin=(0.0, 0.0, 0.0)) -> pd.DataFrame:
    """A record's sensor columns (t and SENSOR_CHANNELS) from a simulated trajectory at the
    record's row times ``traj_t`` (uniform at record_meta['rate_hz'], t[0] is the record's start).

    Noise-free measurements (C++) + Gaussian noise of ``noise_std`` per channel; channels of
    ``channel_rate_hz`` keep every k-th row from the first (a 25 Hz channel at 50 Hz: NaN on odd
    rows); video dropouts empty the video channels. Angles are wrapped to (-pi, pi] and theta
    clipped to [-pi/2, pi/2] after the noise. One numpy Generator from ``seed`` draws the noise
    (channel by channel, in SENSOR_CHANNELS order), then the dropouts. The dropout intervals
    are in ``df.attrs['video_dropouts']``. The caller adds delta_l and delta_r."""
    t = np.asarray(traj_t, float)
    y = measure_trajectory(desc, q, v, vdot, record_meta, effects, gps_origin)
    if y.shape[0] != t.size:
        raise ModelError(f"sensor_table: {t.size} times but {y.shape[0]} states")
    rng = np.random.default_rng(seed)
    noise = record_meta.get("noise_std", {})
    cols = {}
    for j, name in enumerate(SENSOR_CHANNELS):
        cols[name] = y[:, j] + float(noise.get(name, 0.0)) * rng.standard_normal(t.size)
    for name in _WRAPPED:
        cols[name] = np.pi - np.mod(np.pi - cols[name], 2 * np.pi)   # (-pi, pi]
    cols["theta"] = np.clip(cols["theta"], -np.pi / 2, np.pi / 2)
    rate = float(record_meta["rate_hz"])
    rows = np.arange(t.size)
    for name, r in record_meta.get("channel_rate_hz", {}).items():
        if name in cols:
            k = round(rate / float(r))
            cols[name][rows % k != 0] = np.nan
    duration = float(t[-1] - t[0]) + 1.0 / rate if t.size else 0.0
    dropouts = video_dropouts(duration, rng)
    for start, end in dropouts:
        hit = (t - t[0] >= start) & (t - t[0] < end)
        for name in settings("sensors")["dropouts"]["channels"]:
            cols[name][hit] = np.nan
    df = pd.DataFrame({"t": t, **cols})
    df.attrs["video_dropouts"] = [(t[0] + a, t[0] + b) for a, b in dropouts]
    return df


def turbulence_series(w20_ms: float, altitude_m: float, airspeed_ms: float, dt: float, duration: float,
                      seed: int = 0) -> pd.DataFrame:
    """Dryden gusts (MIL-F-8785C low altitude) as a table t, u (along heading), v (right), w (down) [m/s]."""
    g = _core.turbulence_series(w20_ms, altitude_m, airspeed_ms, dt, duration, int(seed))
    return pd.DataFrame({"t": dt * np.arange(g.shape[0]), "u": g[:, 0], "v": g[:, 1], "w": g[:, 2]})


def dryden_psd(f_hz, sigma: float, length_m: float, airspeed_ms: float, lateral: bool) -> np.ndarray:
    """One-sided Dryden PSD [(m/s)^2/Hz] at f [Hz] (MIL-F-8785C): u (lateral=False) or v, w."""
    T, w = length_m / airspeed_ms, 2 * np.pi * np.asarray(f_hz, float)
    x = (T * w) ** 2
    phi = sigma**2 * T / np.pi * ((1 + 3 * x) / (1 + x) ** 2 if lateral else 2 / (1 + x))
    return 2 * np.pi * phi
