"""Figures of flight records (in the style of reports.figures).

The figures' panels are listed in data/plots.toml. Several records overlay (e.g. measured and
simulated); the maneuvers of the first record that has some are shaded and labelled. Channels at a lower rate than the
rows are drawn through their samples only, with the line broken at dropouts.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..config import settings
from .figures import figure, save_png

if TYPE_CHECKING:
    from ..records.record import Record

LINESTYLES = ["-", "--", ":", "-."]


def _line(record: Record, name: str, scale: float, wrap: bool):
    """(t, y) of the channel's samples, NaN-separated where samples are missing or an angle wraps."""
    t, y = record.t, record.channel(name) * scale
    ok = ~np.isnan(y)
    t, y = t[ok], y[ok]
    breaks = np.diff(t) > 1.5 / record.channel_rates[name]
    if wrap:
        breaks |= np.abs(np.diff(y)) > np.pi * scale
    cut = np.flatnonzero(breaks) + 1
    return np.insert(t, cut, np.nan), np.insert(y, cut, np.nan)


def _shade_maneuvers(axes, record: Record) -> None:
    for k, m in enumerate(record.maneuvers):
        for ax in axes:
            ax.axvspan(m.t_start, m.t_end, color="0.85" if k % 2 else "0.93", lw=0, zorder=0)
        axes[0].text(0.5 * (m.t_start + m.t_end), 1.02, m.name, transform=axes[0].get_xaxis_transform(),
                     rotation=35, ha="left", va="bottom", fontsize=7, rotation_mode="anchor")


def plot_record_figure(records, fig_key: str, path) -> Path:
    """Draw figure ``fig_key`` of data/plots.toml for one record or a list of them into PNG ``path``."""
    # Here, not at the top: importing this module loads neither pandas nor matplotlib.
    from ..records.record import Record, RecordError
    records = [records] if isinstance(records, Record) else list(records)
    if not records:
        raise RecordError("plot: no records given")
    figures = settings("plots")
    if fig_key not in figures:
        raise RecordError(f"plot: unknown figure '{fig_key}' (known: {', '.join(figures)})")
    spec = figures[fig_key]
    panels = [p for p in spec["panels"] if any(c in r.data.columns for r in records for c in p["channels"])]
    if not panels:
        wanted = sorted({c for p in spec["panels"] for c in p["channels"]})
        raise RecordError(f"{records[0].where.data_file}: none of the channels of figure '{fig_key}' "
                          f"({', '.join(wanted)}) is in the record")
    fig, axes = figure((10, 1.6 + 2.0 * len(panels)), len(panels), 1, sharex=True, squeeze=False)
    axes = axes[:, 0]
    for ax, panel in zip(axes, panels):
        single = len(panel["channels"]) == 1
        for k, rec in enumerate(records):
            for j, name in enumerate(panel["channels"]):
                if name not in rec.data.columns:
                    continue
                t, y = _line(rec, name, panel.get("scale", 1.0), panel.get("wrap", False))
                label = rec.name if single else (name if len(records) == 1 else f"{name} · {rec.name}")
                ax.plot(t, y, lw=0.8, color=f"C{k if single else j}",
                        ls="-" if single else LINESTYLES[k % len(LINESTYLES)], label=label)
        ax.set_ylabel(panel["ylabel"])
        ax.grid(True, lw=0.3)
        if not single or len(records) > 1:
            ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7, frameon=False)
    axes[-1].set_xlabel("t [s]")
    axes[-1].set_xlim(min(r.t[0] for r in records), max(r.t[-1] for r in records))
    with_card = [r for r in records if r.maneuvers]
    if with_card:
        _shade_maneuvers(axes, with_card[0])
    fig.suptitle(f"{spec['title']} — {', '.join(r.name for r in records)}", fontsize=10)
    return save_png(fig, path, dpi=120)


def plot_relative_motion(records, path) -> Path:
    """Fig. 7 of the paper: xm, ym and psi_rel [deg] over time."""
    return plot_record_figure(records, "relative-motion", path)


def plot_inputs(records, path) -> Path:
    """The actuator strokes delta_l, delta_r over time."""
    return plot_record_figure(records, "inputs", path)


def plot_sensors(records, path) -> Path:
    """Every sensor channel group over time."""
    return plot_record_figure(records, "sensors", path)
