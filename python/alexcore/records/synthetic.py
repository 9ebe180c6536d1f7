"""Synthetic flight records: fly a maneuver card, or the strokes of an existing record, with the
effect library switched on, and measure the flight with the sensor model (``alexcore simulate``).

The flight starts at trim (alexcore.mechanics.flight.Flight.trim) at the record's start position and the
initial heading; process-side effects act in the flight, measurement-side ones in the sensors.
Defaults are in data/synthetic.toml; see docs/cards.md and docs/effects.md.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..config import settings
from ..mechanics.effects import Effect, parse_effects
from ..progress import say
from .cards import Card, inputs_from_record, load_card
from .record import Record, RecordError

# What a flight by --inputs takes over from the record it flies (the rest comes from the sensor model).
INHERITED_META = ("rate_hz", "channel_rate_hz", "noise_std", "camera", "markers_canopy_m", "vehicle")


def initial_heading(record: Record, window_s: float | None = None) -> float:
    """The record's initial heading [rad]: circular mean of its psi samples in the first window_s
    (default: heading_window_s of data/synthetic.toml)."""
    window_s = settings("synthetic")["heading_window_s"] if window_s is None else window_s
    psi = record.channel("psi")
    t = record.t
    ok = np.isfinite(psi) & (t <= t[0] + window_s)
    if not ok.any():
        ok = np.isfinite(psi)
        if not ok.any():
            raise RecordError(f"{record.where.data_file}: column 'psi' has no sample, so no initial heading; "
                              f"give the heading")
        ok &= np.arange(t.size) <= np.flatnonzero(ok)[0]   # the first sample only
    return float(math.atan2(np.sin(psi[ok]).mean(), np.cos(psi[ok]).mean()))


def check_duration(duration) -> float:
    """A flight's duration [s]: a positive, finite number up to max_duration_s (data/synthetic.toml)."""
    top = settings("synthetic")["max_duration_s"]
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not 0 < duration <= top:
        raise ValueError(f"duration must be a number of seconds in (0, {top:g}] (max_duration_s of "
                         f"data/synthetic.toml), got {duration!r}")
    return float(duration)


def check_seed(seed) -> int:
    """A random seed: an integer >= 0 (numpy's SeedSequence takes no negative seed)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    return int(seed)


def seeds(seed: int) -> tuple[int, int]:
    """Independent seeds of the flight (turbulence) and of the sensors (noise, dropouts) from one seed."""
    a, b = np.random.SeedSequence(check_seed(seed)).generate_state(2) & 0x7FFFFFFF   # fit a C int
    return int(a), int(b)


def _jsonable(value):
    """Numbers, strings, lists and dicts of them as plain JSON types (simulator stats, parameters)."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return str(value)


def _flight_plan(source, duration, heading, meta_template: dict):
    """(t, delta_l, delta_r, meta, heading, card name, inputs_from) of a card or a record."""
    meta = dict(meta_template)
    if duration is not None:
        duration = check_duration(duration)
    if heading is not None and not math.isfinite(heading):
        raise ValueError(f"heading must be a finite angle, got {heading!r}")
    if isinstance(source, Record):
        t, dl, dr = inputs_from_record(source)
        if duration is not None:
            keep = t <= t[0] + duration + 0.5 / source.rate_hz
            t, dl, dr = t[keep], dl[keep], dr[keep]
        meta.update({k: source.meta[k] for k in INHERITED_META if k in source.meta})
        meta["maneuvers"] = [{**m, "t_end": min(m["t_end"], float(t[-1]))}
                             for m in source.meta.get("maneuvers", []) if m["t_start"] < t[-1]]
        heading = initial_heading(source) if heading is None else heading
        return t, dl, dr, meta, heading, None, str(source.source or source.name)
    card = load_card(source)
    if duration is not None:
        card = card.for_duration(duration)
    rate = float(meta["rate_hz"])
    t = np.arange(int(round(card.duration_s * rate)) + 1) / rate
    dl, dr = card.inputs(t)
    meta["maneuvers"] = card.maneuvers
    heading = math.radians(settings("synthetic")["heading_deg"]) if heading is None else heading
    return t, dl, dr, meta, heading, card.name, None


def simulate_record(source: Card | Record | str, duration: float | None = None, effects=(), seed: int = 0,
                    name: str | None = None, params: dict | None = None, heading: float | None = None,
                    model_file=None, progress=say) -> tuple[Record, dict]:
    """Fly a card (a Card, or a built-in card's name or a card file) or a Record's strokes and
    return the synthetic record and its truth (the NAME.truth.json dict).

    duration [s]: the card cut or extended with trim (default: the card's), or the record cut;
    effects: as parse_effects; heading [rad]: initial heading (default: data/synthetic.toml for a
    card, the record's first psi samples for a record); params: parameter overrides by name."""
    effects: list[Effect] = parse_effects(effects)
    from ..mechanics.flight import Flight
    from .sensors import record_meta_template, sensor_table
    say = progress or (lambda message: None)
    t, dl, dr, meta, heading, card_name, inputs_from = _flight_plan(source, duration, heading, record_meta_template())
    flight_seed, sensor_seed = seeds(seed)
    started = time.perf_counter()
    say(f"simulate: building the flight model (effects: {', '.join(e.name for e in effects) or 'none'})")
    flight = Flight.build(effects=effects, params=params or {}, model_file=model_file)
    position = tuple(settings("synthetic")["start_position_ned_m"])
    trim = flight.trim(delta_l=float(dl[0]), delta_r=float(dr[0]), heading=heading, position=position)
    say(f"simulate: trim at heading {math.degrees(heading):.1f} deg: airspeed {trim.airspeed:.2f} m/s, "
        f"sink {trim.sink_rate:.2f} m/s, L/D {trim.glide_ratio:.2f}")
    say(f"simulate: flying {t[-1] - t[0]:.1f} s ({t.size} samples) ...")
    traj = flight.simulate(t - t[0], dl, dr, x0=trim, seed=flight_seed)
    say(f"simulate: flown in {time.perf_counter() - started:.1f} s; sensors ...")
    table = sensor_table(flight.description, traj.t, traj.q, traj.v, traj.vdot, meta,
                         effects=effects, seed=sensor_seed)
    table = table.drop(columns=["delta_l", "delta_r"], errors="ignore")   # the commanded strokes are ours
    table["t"] = t   # the record's own times (a flown record may not start at 0)
    table.insert(1, "delta_l", dl)
    table.insert(2, "delta_r", dr)
    flight_name = name or f"sim_{card_name or source.name}"
    meta["flight"] = flight_name
    what = f"maneuver card {card_name}" if card_name else f"the strokes of {inputs_from}"
    meta["notes"] = (f"synthetic record (alexcore simulate), {what}; effects: "
                     f"{', '.join(e.name for e in effects) or 'none'}; seed {seed}")
    record = Record(table, meta)
    truth = {
        "effects": [e.to_dict() for e in effects],
        "parameters": _jsonable(flight.parameters),
        "seed": int(seed),
        "card": card_name,
        "maneuver_card": card_name,
        "inputs_from": inputs_from,
        "derived": {"heading0_rad": float(heading), "duration_s": float(t[-1] - t[0]),
                    "start_position_ned_m": list(position), "flight_seed": flight_seed, "sensor_seed": sensor_seed,
                    "lateral_parameters": list(flight.lateral_parameters),
                    "trim": {"airspeed_ms": float(trim.airspeed), "sink_rate_ms": float(trim.sink_rate),
                             "glide_ratio": float(trim.glide_ratio), "alpha_rad": float(trim.alpha)}},
        "simulator": settings("synthetic")["simulator"],
        # Without the wall-clock time: the same command and seed write the same bytes.
        "simulation_stats": _jsonable({k: v for k, v in traj.stats.to_dict().items() if k != "wall_s"}),
    }
    say(f"simulate: done in {time.perf_counter() - started:.1f} s")
    return record, truth


def simulation_files(dest) -> list:
    """[NAME.csv, NAME.json, NAME.truth.json] of the stem dest (NAME, NAME.csv or NAME.json)."""
    from pathlib import Path

    from .record import record_files
    csv_path, json_path = record_files(dest)
    return [csv_path, json_path, Path(f"{csv_path.with_suffix('')}.truth.json")]


def write_simulation(record: Record, truth: dict, dest) -> list:
    """Write NAME.csv + NAME.json (write_record) and NAME.truth.json (whole or not at all);
    dest is the stem NAME (a path). Returns the paths written."""
    import json

    from ..atomic import atomic_outputs
    from .record import write_record
    text = json.dumps(truth, indent=1, allow_nan=False) + "\n"   # fails here, before any file is written
    *pair, truth_path = simulation_files(dest)
    paths = write_record(record, pair[0])
    with atomic_outputs(truth_path) as (tmp,):
        tmp.write_text(text, encoding="utf-8")
    return [*paths, truth_path]
