"""Experiment design: a maneuver card that maximises the information of chosen parameters
(D-optimal on the full output sensitivities of the flight model at its nominal values).

The card is assembled greedily from the blocks of data/design.toml (doublets, turns, a sweep, a
symmetric pull, each followed by a recovery in trim): at every step the block whose addition
gives the largest log det of the normalised Fisher information is appended, until the duration
is filled. The information of a card is that of an output-error fit of its record:
sum_k S_k^T R^-1 S_k over the fitted channels and valid samples, S the IDAS sensitivities and R
the records' stated sensor noise. Normalised by the nominal parameter magnitudes, so that
log det does not depend on units; a ridge keeps it finite while the card is still short.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import settings
from ..progress import say as progress_line
from ..records.cards import Card, card_from_dict, load_card


@dataclass
class Information:
    """The Fisher information of a card for `names` at their nominal values `theta`."""
    names: list
    theta: np.ndarray
    matrix: np.ndarray

    def normalised(self) -> np.ndarray:
        scale = np.where(np.abs(self.theta) > 0, np.abs(self.theta), 1.0)
        return self.matrix * np.outer(scale, scale)

    def log_det(self) -> float:
        m = self.normalised()
        ridge = settings("design")["design"]["ridge"] * max(np.trace(m), 1e-300) / len(m)
        sign, value = np.linalg.slogdet(m + ridge * np.eye(len(m)))
        return float(value) if sign > 0 else -math.inf

    def relative_std(self) -> dict:
        """Predicted Cramer-Rao std / |nominal value| per parameter (inf where not identifiable)."""
        m = self.normalised()
        try:
            cov = np.linalg.inv(m)
        except np.linalg.LinAlgError:
            return {n: math.inf for n in self.names}
        return {n: float(math.sqrt(c)) if c > 0 else math.inf for n, c in zip(self.names, np.diag(cov))}


def card_information(card: Card, params="lateral", channels=None) -> Information:
    """The information of the record that flying `card` gives (nominal model, the records' noise)."""
    from .flight_fit import _parameter_names, record_simulator
    FIT = settings("fitting")
    from ..mechanics.flight import Flight
    from ..records.synthetic import simulate_record
    flight = Flight.build()
    names = _parameter_names(flight, params)
    channels = list(channels or FIT["channels"])
    # The record's samples are not used, only its strokes, heading, dropouts and sensor layout.
    record, _ = simulate_record(card, seed=0, progress=None)
    p0, system_names = flight.parameter_vector(), list(flight.system.parameter_names)
    theta = np.array([p0[system_names.index(n)] for n in names])
    sim = record_simulator(flight, record, names, channels)
    out = sim.sensitivities(theta)
    if out is None:
        raise RuntimeError("the flight simulator gave no sensitivities")
    _, dY = out
    S = np.stack([np.asarray(d) for d in dY], axis=2)                  # samples x channels x parameters
    valid = np.column_stack([~np.isnan(record.channel(c)) for c in channels])
    weight = np.array([1.0 / record.noise_std[c] ** 2 for c in channels])
    S = np.where(valid[:, :, None], S, 0.0)
    M = np.einsum("kcp,c,kcq->pq", S, weight, S)
    return Information(names, theta, M)


def _card(name: str, duration: float, blocks: list[dict], about: str) -> Card:
    """The card of the chosen blocks, each followed by a recovery, filled up with trim to `duration`."""
    cfg = settings("design")["design"]
    segments, t = [{"name": "trim", "kind": "trim", "t_start": 0.0, "t_end": cfg["lead_trim_s"]}], cfg["lead_trim_s"]
    for k, b in enumerate(blocks, 1):
        segments.append({"name": f"{k} {b['kind']}", "kind": b["kind"], "t_start": t, "t_end": t + b["length_s"],
                         **b["params"]})
        t += b["length_s"]
        segments.append({"name": "recovery", "kind": "trim", "t_start": t, "t_end": t + cfg["recovery_s"]})
        t += cfg["recovery_s"]
    if t < duration:
        segments.append({"name": "trim", "kind": "trim", "t_start": t, "t_end": duration})
    return card_from_dict({"card": {"name": name, "about": about, "duration_s": float(max(t, duration))},
                           "segment": segments})


def design_card(params="lateral", duration: float = 120.0, channels=None, name: str = "designed",
                progress=True) -> tuple[Card, list[dict], Information]:
    """The greedy D-optimal card of `duration` s: (card, chosen blocks, its information)."""
    say = progress_line if progress else (lambda m: None)
    library, cfg = settings("design")["block"], settings("design")["design"]
    block_time = lambda b: b["length_s"] + cfg["recovery_s"]   # noqa: E731
    chosen: list[dict] = []
    used = cfg["lead_trim_s"]
    while True:
        fitting = [b for b in library if used + block_time(b) <= duration + 1e-9]
        if not fitting:
            break
        scored = []
        for b in fitting:
            info = card_information(_card(name, 0.0, chosen + [b], ""), params, channels)
            scored.append((info.log_det(), b, info))
        value, block, _ = max(scored, key=lambda s: s[0])
        chosen.append(block)
        used += block_time(block)
        say(f"[design] block {len(chosen)}: {block['kind']} {block['params']} (log det {value:.2f}, "
            f"{used:.1f} of {duration:.0f} s)")
    if not chosen:
        raise ValueError(f"--duration {duration:g}: a card this short has no room for any design block after "
                         f"{cfg['lead_trim_s']:g} s of trim")
    about = "D-optimal (greedy) for " + (params if isinstance(params, str) else ", ".join(params))
    card = _card(name, duration, chosen, about)
    return card, chosen, card_information(card, params, channels)


def reference_information(duration: float, params="lateral", channels=None) -> Information:
    """The information of the reference card (data/design.toml), cut or extended to `duration`."""
    return card_information(load_card(settings("design")["design"]["reference_card"]).for_duration(duration), params,
                            channels)


def _value(v) -> str:
    if isinstance(v, str):   # a TOML basic string: backslash, quote and control characters escaped
        return '"' + "".join(f"\\u{ord(ch):04x}" if ch in '"\\' or ord(ch) < 0x20 or ord(ch) == 0x7f else ch
                             for ch in v) + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else str(v)


def card_toml(card: Card, header: str = "") -> str:
    """The card as a card file (docs/cards.md), readable by load_card."""
    lines = [f"# {line}" for line in header.splitlines()] + [
        "[card]", f"name = {_value(card.name)}", f"about = {_value(card.about)}",
        f"duration_s = {_value(float(card.duration_s))}", ""]
    for s in card.segments:
        lines += ["[[segment]]", f"name = {_value(s.name)}", f"kind = {_value(s.kind)}",
                  f"t_start = {_value(float(s.t_start))}", f"t_end = {_value(float(s.t_end))}"]
        lines += [f"{k} = {_value(v)}" for k, v in s.params.items()]
        lines.append("")
    return "\n".join(lines)
