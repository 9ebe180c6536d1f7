"""What the diagnosis judges: the channels every record carries with a stated noise, and the
candidates those channels can see. Records as they come from a real flight may lack the video (no
camera channels, no `camera`, no `markers_canopy_m`) or a channel's noise_std."""
from __future__ import annotations

import math
import warnings

import numpy as np

from ..config import settings
from ..records.record import RecordError
from ..records.sensors import SENSOR_CHANNELS
from .settings import ALL_EFFECTS, CONFIG

VIDEO_CHANNELS = tuple(settings("sensors")["dropouts"]["channels"])


class ChannelWarning(UserWarning):
    """A channel a record carries that the diagnosis cannot judge (no positive noise_std)."""


def _carries(rec, c) -> bool:
    return c in rec.data.columns and bool(np.any(rec.valid(c)))


def _noise(rec, c) -> float:
    s = rec.noise_std.get(c)
    return float(s) if isinstance(s, (int, float)) and math.isfinite(s) and s > 0 else math.nan


def _label(records) -> str:
    return ", ".join(str(r.source or r.name) for r in records)


def judged_channels(train, holdout, requested=None) -> list[str]:
    """The channels judged: those of `requested` (default: diagnosis.toml's list) that every record
    carries with a positive noise_std. A carried channel without noise_std is skipped with a warning
    naming it and the record, or is an error if the user asked for it; a requested channel that a
    record lacks is an error. Records that share no judged channel: an error naming both sets."""
    records = list(train) + list(holdout)
    if requested is not None:
        unknown = [c for c in requested if c not in SENSOR_CHANNELS]
        if unknown:
            raise ValueError(f"--channels: unknown channel(s) {', '.join(unknown)} (known: {', '.join(SENSOR_CHANNELS)})")
        for rec in records:
            for c in requested:
                if not _carries(rec, c):
                    raise RecordError(f"{rec.where.data_file}: record '{rec.name}' lacks channel '{c}' "
                                      f"that --channels asks for")
                if math.isnan(_noise(rec, c)):
                    raise RecordError(f"{rec.where.meta_file}: field 'noise_std' has no positive value for "
                                      f"channel '{c}' that --channels asks for")
        return list(requested)
    wanted = list(CONFIG["channels"])
    usable = []
    for c in wanted:
        ok = True
        for rec in records:
            if not _carries(rec, c):
                ok = False
            elif math.isnan(_noise(rec, c)):
                warnings.warn(f"{rec.where.meta_file}: field 'noise_std' has no positive value for channel '{c}': "
                              f"the channel is not judged", ChannelWarning, stacklevel=3)
                ok = False
        if ok:
            usable.append(c)
    if not usable:
        raise RecordError(f"the training records ({_label(train)}) and the hold-out records ({_label(holdout)}) "
                          f"share no channel that the diagnosis can judge (each needs a positive noise_std; "
                          f"judged channels: {', '.join(wanted)})")
    return usable


def has_camera(records) -> bool:
    """Every record states its camera and marker layout (what the camera-side candidates need)."""
    return all(isinstance(r.meta.get("camera"), dict) and r.meta.get("markers_canopy_m") for r in records)


def applicable(effects, channels, records) -> tuple[list[str], dict[str, str]]:
    """(the candidates that the judged channels can see, {skipped candidate: why}). A candidate with
    `needs` in diagnosis.toml is skipped when none of those channels is judged; camera-side
    candidates also need every record's camera."""
    kept, skipped = [], {}
    for name in effects:
        if name not in CONFIG["candidates"]:
            raise ValueError(f"unknown candidate effect '{name}' (known: {', '.join(ALL_EFFECTS)})")
        needs = CONFIG["candidates"][name].get("needs", [])
        if needs and not set(needs) & set(channels):
            skipped[name] = f"none of its channels ({', '.join(needs)}) is judged"
        elif set(needs) & set(VIDEO_CHANNELS) and not has_camera(records):
            skipped[name] = "a record states no camera or marker layout"
        else:
            kept.append(name)
    return kept, skipped
