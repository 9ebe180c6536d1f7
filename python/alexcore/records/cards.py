"""Maneuver cards: the flight-test programme as data (data/cards/*.toml, docs/cards.md).

A card is a list of segments in time (trim, turn, doublet, symmetric brake, pulse, sweep). Each
segment gives a *target* for the two actuator strokes; the commanded strokes are that target
passed through the actuator's slew limit (``rate_limit_m_per_s``), evaluated on a fine grid
(``step_s``) and interpolated linearly, so ``card.inputs(t)`` works at any t. Segment kinds and
their parameters are listed in data/card_kinds.toml.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config import DATA_DIR, settings
from ..keys import check_keys, check_table, read_toml
from .record import Record, RecordError

CARD_DIR = DATA_DIR / "cards"
SIDES = ("left", "right")
_SEGMENT_KEYS = ("name", "kind", "t_start", "t_end")


class CardError(ValueError):
    """A maneuver card that cannot be used; the message names the file and the segment."""


def limits() -> dict[str, float]:
    """Full stroke, actuator slew limit and command step of every card (data/card_kinds.toml [limits])."""
    return settings("card_kinds")["limits"]


@dataclass(frozen=True)
class Segment:
    """One segment of a card: times in s from the card's start, parameters as data/card_kinds.toml."""
    name: str
    kind: str
    t_start: float
    t_end: float
    params: dict = field(default_factory=dict)

    def target(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Target strokes (delta_l, delta_r) at times t inside the segment (s, card time)."""
        return _TARGETS[self.kind](self.params, np.asarray(t, float) - self.t_start, self.t_end - self.t_start)


def _ramp_hold(tau, up, down, ramp, amplitude):
    """A trapezoid: 0 -> amplitude over [up, up + ramp], back to 0 over [down - ramp, down]."""
    if ramp <= 0.0:
        return np.where((tau >= up) & (tau <= down), amplitude, 0.0)
    return amplitude * np.clip(np.minimum((tau - up) / ramp, (down - tau) / ramp), 0.0, 1.0)


def _one_side(side, stroke):
    zero = np.zeros_like(stroke)
    return (stroke, zero) if side == "left" else (zero, stroke)


def _trim(p, tau, length):
    return np.zeros_like(tau), np.zeros_like(tau)


def _turn(p, tau, length):
    return _one_side(p["side"], _ramp_hold(tau, 0.0, length, p["ramp_s"], p["amplitude_m"]))


def _symmetric(p, tau, length):
    s = _ramp_hold(tau, 0.0, length, p["ramp_s"], p["amplitude_m"])
    return s, s.copy()


def _pulse(p, tau, length):
    end = 2.0 * p["ramp_s"] + p["hold_s"]
    return _one_side(p["side"], _ramp_hold(tau, 0.0, end, p["ramp_s"], p["amplitude_m"]))


def _doublet(p, tau, length):
    edges = np.concatenate([[0.0], np.cumsum(p["pattern"]) * p["unit_s"]])
    step = np.searchsorted(edges, tau, side="right") - 1          # index of the step holding tau
    inside = (step >= 0) & (step < len(p["pattern"]))
    first_is_right = p["first"] == "right"
    right = inside & ((step % 2 == 0) == first_is_right)
    left = inside & ~right
    return np.where(left, p["amplitude_m"], 0.0), np.where(right, p["amplitude_m"], 0.0)


def _sweep(p, tau, length):
    f0, f1 = p["f0_hz"], p["f1_hz"]
    phase = 2.0 * np.pi * (f0 * tau + 0.5 * (f1 - f0) / length * tau ** 2)   # linear chirp
    swing = p["amplitude_m"] * np.sin(phase) * (1.0 if p["first"] == "right" else -1.0)
    return p["offset_m"] - swing, p["offset_m"] + swing


_TARGETS = dict(trim=_trim, turn=_turn, symmetric=_symmetric, pulse=_pulse, doublet=_doublet, sweep=_sweep)


def _segment_length_needed(kind: str, p: dict) -> float:
    if kind == "pulse":
        return 2.0 * p["ramp_s"] + p["hold_s"]
    if kind == "doublet":
        return float(sum(p["pattern"])) * p["unit_s"]
    if kind in ("turn", "symmetric"):
        return 2.0 * p["ramp_s"]
    return 0.0


@dataclass(frozen=True, eq=False)
class Card:
    """A maneuver card. ``inputs(t)`` -> commanded strokes (delta_l, delta_r) in m; ``maneuvers`` ->
    the record JSON's list. Build it with :func:`load_card` or :func:`card_from_dict`."""
    name: str
    duration_s: float
    segments: tuple[Segment, ...]
    rate_limit_m_per_s: float
    step_s: float
    about: str = ""
    source: str = "<card>"

    def __post_init__(self):
        # The slew-limited command is stateful, so it is made once on the fine grid.
        n = int(round(self.duration_s / self.step_s))
        grid = np.arange(n + 1) / (1.0 / self.step_s)   # k / rate: exact at the grid's round times
        target = np.zeros((2, grid.size))
        for seg in self.segments:
            # [t_start, t_end), closed at the card's end so that its last instant has a segment
            k = (grid >= seg.t_start) & ((grid < seg.t_end) | ((seg.t_end >= self.duration_s) & (grid <= seg.t_end)))
            target[0, k], target[1, k] = seg.target(grid[k])
        object.__setattr__(self, "_grid", grid)
        object.__setattr__(self, "_strokes", _slew_limited(target, self.rate_limit_m_per_s * self.step_s))

    def __repr__(self):
        return f"Card('{self.name}', {self.duration_s:g} s, {len(self.segments)} segments)"

    def inputs(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Commanded strokes (delta_l, delta_r) [m] at times t [s]; before 0 and after the card's
        end they hold their first and last values."""
        t = np.asarray(t, float)
        return np.interp(t, self._grid, self._strokes[0]), np.interp(t, self._grid, self._strokes[1])

    @property
    def maneuvers(self) -> list[dict]:
        """The segments as FORMAT.md's "maneuvers" list."""
        return [{"name": s.name, "t_start": s.t_start, "t_end": s.t_end} for s in self.segments]

    def for_duration(self, duration_s: float) -> "Card":
        """This card flown for another duration: segments past it dropped or cut, and, if longer,
        a closing trim segment."""
        if not (duration_s > 0 and math.isfinite(duration_s)):
            raise CardError(f"{self.source}: duration must be a positive number of seconds, got {duration_s!r}")
        segs = [Segment(s.name, s.kind, s.t_start, min(s.t_end, duration_s), s.params)
                for s in self.segments if s.t_start < duration_s]
        end = segs[-1].t_end if segs else 0.0
        if end < duration_s:
            segs.append(Segment("trim", "trim", end, float(duration_s), {}))
        return Card(self.name, float(duration_s), tuple(segs), self.rate_limit_m_per_s, self.step_s,
                    self.about, self.source)


def _slew_limited(target: np.ndarray, max_step: float) -> np.ndarray:
    """u_k = u_(k-1) + clip(target_k - u_(k-1), +-max_step), from u_(-1) = 0 (lines released).
    Where u has caught up with a target that moves less than max_step per step, u = target; only
    the ramps after larger jumps are stepped through one by one."""
    out = target.copy()
    for line, res in zip(target, out):
        values = line.tolist()
        jumps = np.flatnonzero(np.abs(np.diff(line, prepend=0.0)) > max_step)
        k = 0
        for j in jumps.tolist():
            if j < k:
                continue   # inside a ramp already stepped through
            u, k = (values[j - 1] if j > 0 else 0.0), j
            while k < len(values):
                step = values[k] - u
                if abs(step) <= max_step:
                    k += 1   # caught up: u follows the target again
                    break
                u += max_step if step > 0 else -max_step
                res[k] = u
                k += 1
    return out


def _parameter(kind: str, spec: dict, raw: dict, key: str, where: str):
    if key not in raw:
        if "default" not in spec:
            raise CardError(f"{where}: kind '{kind}' needs '{key}' ({spec.get('about', '')})")
        return spec["default"]
    value = raw[key]
    if key in ("side", "first"):
        if value not in SIDES:
            raise CardError(f"{where}: '{key}' must be 'left' or 'right', got {value!r}")
        return value
    if key == "pattern":
        if not (isinstance(value, list) and value and all(isinstance(n, int) and n > 0 for n in value)):
            raise CardError(f"{where}: 'pattern' must be a list of positive integers, got {value!r}")
        return list(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise CardError(f"{where}: '{key}' must be a non-negative number ({spec.get('unit', '')}), got {value!r}")
    return float(value)


def _segment(raw: dict, k: int, source: str) -> Segment:
    raw = check_table(raw, f"{source}: segment[{k}]", CardError)
    where = f"{source}: segment[{k}] '{raw.get('name', '?')}'"
    if not isinstance(raw.get("name", ""), str):
        raise CardError(f"{where}: 'name' must be a string, got {raw['name']!r}")
    kind, kinds = raw.get("kind"), settings("card_kinds")["kind"]
    if not isinstance(kind, str) or kind not in kinds:
        raise CardError(f"{where}: unknown kind {kind!r} (known: {', '.join(kinds)})")
    specs = {key: s for key, s in kinds[kind].items() if isinstance(s, dict)}
    check_keys(raw, [*_SEGMENT_KEYS, *specs], f"{where} (kind '{kind}')", CardError)
    for key in _SEGMENT_KEYS[2:]:
        v = raw.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise CardError(f"{where}: '{key}' must be a number (s), got {v!r}")
    if not raw["t_start"] < raw["t_end"]:
        raise CardError(f"{where}: t_end = {raw['t_end']!r} is not after t_start = {raw['t_start']!r}")
    params = {key: _parameter(kind, s, raw, key, where) for key, s in specs.items()}
    stroke_max = limits()["stroke_max_m"]
    peak = params.get("amplitude_m", 0.0) + params.get("offset_m", 0.0)
    if peak > stroke_max:
        raise CardError(f"{where}: the stroke reaches {peak:g} m, beyond the full stroke {stroke_max:g} m")
    if params.get("offset_m", math.inf) < params.get("amplitude_m", 0.0):
        raise CardError(f"{where}: offset_m {params['offset_m']:g} < amplitude_m {params['amplitude_m']:g} "
                        f"would push a line below 0")
    length = float(raw["t_end"]) - float(raw["t_start"])
    if _segment_length_needed(kind, params) > length + 1e-9:
        raise CardError(f"{where}: the {kind} needs {_segment_length_needed(kind, params):g} s, "
                        f"but the segment lasts {length:g} s")
    return Segment(str(raw.get("name", kind)), kind, float(raw["t_start"]), float(raw["t_end"]), params)


def card_from_dict(raw: dict, source: str = "<card>") -> Card:
    """A card from its TOML table ``{card = {name, duration_s, ...}, segment = [...]}``."""
    check_keys(raw, ("card", "segment"), f"{source}: top level", CardError)
    head = raw.get("card")
    if not isinstance(head, dict):
        raise CardError(f"{source}: no [card] table")
    check_keys(head, ("name", "about", "duration_s", "rate_limit_m_per_s", "step_s"), f"{source}: [card]", CardError)
    for key in ("name", "about"):
        if not isinstance(head.get(key, ""), str):
            raise CardError(f"{source}: [card]: '{key}' must be a string, got {head[key]!r}")
    if not isinstance(raw.get("segment", []), list):
        raise CardError(f"{source}: 'segment' must be an array of tables ([[segment]]), got {raw['segment']!r}")
    duration = head.get("duration_s")
    for key, v in (("duration_s", duration), ("rate_limit_m_per_s", head.get("rate_limit_m_per_s", 1.0)),
                   ("step_s", head.get("step_s", 1.0))):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (v > 0 and math.isfinite(v)):
            raise CardError(f"{source}: [card]: '{key}' must be a positive number, got {v!r}")
    segments = tuple(_segment(s, k, source) for k, s in enumerate(raw.get("segment", [])))
    for k, (a, b) in enumerate(zip(segments, segments[1:])):
        if b.t_start < a.t_end - 1e-9:
            raise CardError(f"{source}: segment[{k + 1}] '{b.name}' starts at {b.t_start:g} s, before "
                            f"segment[{k}] '{a.name}' ends ({a.t_end:g} s)")
    if segments and (segments[0].t_start < 0 or segments[-1].t_end > duration + 1e-9):
        raise CardError(f"{source}: segments span [{segments[0].t_start:g}, {segments[-1].t_end:g}] s, "
                        f"outside the card's [0, {duration:g}] s")
    return Card(str(head.get("name", Path(source).stem)), float(duration), segments,
                float(head.get("rate_limit_m_per_s", limits()["rate_limit_m_per_s"])),
                float(head.get("step_s", limits()["step_s"])), str(head.get("about", "")), source)


def card_names() -> list[str]:
    """The built-in cards (data/cards/*.toml)."""
    return sorted(p.stem for p in CARD_DIR.glob("*.toml"))


def load_card(name_or_path) -> Card:
    """A built-in card by name ("A", "B", "trim", "turns", "doublet", "symmetric", "standard") or a
    card file (TOML) by path."""
    if isinstance(name_or_path, Card):
        return name_or_path
    path = CARD_DIR / f"{name_or_path}.toml"
    if not path.is_file():
        path = Path(name_or_path)
        if not path.is_file():
            raise CardError(f"unknown card '{name_or_path}': neither a built-in card ({', '.join(card_names())}) "
                            f"nor a card file")
    return card_from_dict(read_toml(path, CardError, "card file"), str(path))


def inputs_from_record(record: Record) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, delta_l, delta_r) of a record, the commanded strokes it was flown with (``--inputs``)."""
    for name in ("delta_l", "delta_r"):
        if name not in record.data.columns:
            raise RecordError(f"{record.where.data_file}: no column '{name}': the record holds no strokes to fly")
        bad = np.flatnonzero(~np.isfinite(record.data[name].to_numpy(dtype=float)))
        if bad.size:
            raise RecordError(f"{record.where.at(int(bad[0]), name)}: missing stroke ({bad.size} rows): "
                              f"the commanded strokes must be complete to be flown")
    return record.t, record.channel("delta_l"), record.channel("delta_r")
