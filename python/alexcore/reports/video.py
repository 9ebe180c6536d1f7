"""The figure of a tracked video (in the style of reports.figures): xm, ym, psi_rel and the
tracking quality per frame (``alexcore track --plot``)."""
from __future__ import annotations

from .figures import figure, save_png


def plot_track(df, path) -> None:
    """df: the frames of reconstruction.video.track."""
    fig, axes = figure((10, 8), 4, 1, sharex=True)
    for ax, col, unit in zip(axes, ["xm", "ym", "psi_rel"], ["m", "m", "rad"]):
        ax.plot(df["t"], df[col], lw=0.8)
        ax.set_ylabel(f"{col} [{unit}]")
    axes[3].step(df["t"], df["quality"], where="mid", lw=0.8)
    axes[3].set_yticks([0, 1, 2], ["tracked", "coasted", "lost"])
    axes[3].set_xlabel("t [s]")
    save_png(fig, path, dpi=100)
