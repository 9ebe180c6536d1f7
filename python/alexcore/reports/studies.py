"""The figures of the section-10 studies (in the style of reports.figures; docs/studies.md): the
branch switches (the paper's Fig. 12), the parameter doubling, rigid against flexible."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..config import settings
from ..mechanics.studies import NOMINAL, RIGID, Run
from .figures import figure, save_png


def _figure(rows: int, height: float = 2.4):
    fig, axes = figure((10, 1.2 + height * rows), rows, 1, squeeze=False)
    return fig, axes[:, 0]


def plot_switches(runs: dict[str, Run], table: pd.DataFrame, path: Path) -> Path:
    """Fig. 12 of the paper: psi_rel nominal and with each branch off, the contributions, the shares."""
    fig, (a, b, c) = _figure(3)
    nom = runs[NOMINAL]
    a.plot(nom.t, np.degrees(nom.channels["psi_rel"]), "k", lw=1.4, label="nominal")
    rows = table[table["switch"] != "(nominal)"]
    for k, n in enumerate(rows["switch"]):
        r = runs[f"without {n}"]
        a.plot(r.t, np.degrees(r.channels["psi_rel"]), lw=0.8, color=f"C{k}", label=f"without {n}")
        b.plot(r.t, np.degrees(nom.channels["psi_rel"] - r.channels["psi_rel"]), lw=0.8, color=f"C{k}", label=n)
    a.set_ylabel("psi_rel [deg]")
    b.set_ylabel("contribution [deg]")
    b.set_xlabel("t [s]")
    for ax in (a, b):
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    c.barh(rows["switch"], rows["share"].fillna(0.0), color=[f"C{k}" for k in range(len(rows))])
    c.invert_yaxis()
    c.set_xlabel("share of the nominal psi_rel: RMS(contribution) / RMS(nominal)")
    c.grid(True, axis="x", lw=0.3)
    fig.suptitle("Branch switches: contributions to the relative yaw (standard input)", fontsize=10)
    return save_png(fig, path, dpi=110)


def plot_doubling(table: pd.DataFrame, path: Path) -> Path:
    fig, (ax,) = _figure(1, height=0.28 * len(table) + 1.0)
    y = np.arange(len(table))
    width = 0.8 / len(settings("studies")["channels"])
    for k, c in enumerate(settings("studies")["channels"]):
        ax.barh(y + (k - 1) * width, table[f"d_{c}"].fillna(0.0), height=width, label=c, color=f"C{k}")
    ax.set_yticks(y, table["parameter"])
    ax.invert_yaxis()
    ax.set_xlabel("RMS(response doubled - nominal) / RMS(nominal)")
    ax.grid(True, axis="x", lw=0.3)
    ax.legend(fontsize=8)
    fig.suptitle("Parameter doubling: change of the relative-motion response, ranked", fontsize=10)
    return save_png(fig, path, dpi=110)


def plot_rigid(runs: dict[str, Run], path: Path) -> Path:
    fig, axes = _figure(3)
    for label, style in ((NOMINAL, "-"), (RIGID, "--")):
        r = runs[label]
        name = "flexible" if label == NOMINAL else "rigid"
        axes[0].plot(r.t, np.degrees(r.heading_rate), style, lw=1.0, label=name)
        axes[1].plot(r.t, np.degrees(r.heading), style, lw=1.0, label=name)
        axes[2].plot(r.t, np.degrees(r.channels["psi_rel"]), style, lw=1.0, label=name)
    for ax, ylabel in zip(axes, ("capsule heading rate [deg/s]", "heading change [deg]", "psi_rel [deg]")):
        ax.set_ylabel(ylabel)
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Rigid against flexible system (standard input)", fontsize=10)
    return save_png(fig, path, dpi=110)
