"""The figures of a fit (in the style of reports.figures): the paper's Fig. 11 for a flight fit (inputs,
and measured against simulated channels of the first fitted record), a state-space fit's outputs and
residuals, the structure check's likelihood ratios, a designed card against the reference card."""
from __future__ import annotations

import numpy as np

from ..config import settings
from .figures import figure, save_png


def _display(channel: str) -> tuple[str, float]:
    """The channel's label with its unit, and the factor from SI (data/records.toml [display])."""
    records = settings("records")
    shown = records["display"].get(records["channels"].get(channel, {}).get("dimension"))
    return (f"{channel} [{shown['unit']}]", shown.get("scale", 1.0)) if shown else (channel, 1.0)


def plot_fit(fit, path, record: int = 0):
    s = fit.series[record]
    n = len(fit.channels) + 1
    fig, axes = figure((10, 1.6 * n + 1), n, 1, sharex=True)
    axes[0].plot(s["t"], s["delta_l"], label="delta_l")
    axes[0].plot(s["t"], s["delta_r"], label="delta_r")
    axes[0].set_ylabel("stroke [m]")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title(f"{s['name']}: measured and simulated with the fitted parameters ({', '.join(fit.parameters[:6])}"
                      f"{'…' if len(fit.parameters) > 6 else ''})", fontsize=9)
    for ax, j, c in zip(axes[1:], range(len(fit.channels)), fit.channels):
        label, k = _display(c)
        m, y = s["measured"][:, j], s["simulated"][:, j]
        ok = ~np.isnan(m)
        ax.plot(s["t"][ok], k * m[ok], ".", ms=1.5, color="0.5", label="measured")
        ax.plot(s["t"], k * y, "-", lw=1.0, color="C3", label="simulated")
        ax.set_ylabel(label)
    axes[1].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    save_png(fig, path, dpi=110)


def plot_estimate(result, path, t=None):
    """A state-space fit (FitResult): measured and model outputs per channel, residuals beside them."""
    ym = np.vstack(result.model_outputs) if isinstance(result.model_outputs, list) else result.model_outputs
    e = np.vstack(result.residuals) if isinstance(result.residuals, list) else result.residuals
    x = np.arange(len(ym)) if t is None else np.asarray(t)
    names = list(result.channels)
    fig, axes = figure((11, 1.8 * len(names)), len(names), 2, sharex=True, squeeze=False)
    for j, name in enumerate(names):
        axes[j, 0].plot(x, ym[:, j] + e[:, j], "k", lw=0.8, label="measured")
        axes[j, 0].plot(x, ym[:, j], "r", lw=0.8, label="simulated" if result.method == "output-error" else "predicted")
        axes[j, 0].set_ylabel(name)
        axes[j, 1].plot(x, e[:, j], "b", lw=0.6)
        c = result.channels[name]
        axes[j, 1].set_title(f"RMS {c.rms:.3g}, Theil {c.theil:.3f}, Ljung-Box p {c.ljung_box_p:.2g}", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    axes[0, 0].set_title(f"{result.method}: cost {result.cost:.6g}")
    axes[-1, 0].set_xlabel("t [s]" if t is not None else "sample")
    axes[-1, 1].set_xlabel("t [s]" if t is not None else "sample")
    save_png(fig, path, dpi=90)


def plot_structure_check(check, path, threshold: float):
    """Per step, the likelihood ratio of each freed candidate against the significance threshold."""
    n = max(len(check.steps), 1)
    rows = max((len(r) for r in check.steps), default=1)
    fig, axes = figure((4.5 * n, 0.3 * rows + 1.8), 1, n, squeeze=False)
    for k, (ax, ranking) in enumerate(zip(axes[0], check.steps), 1):
        cands = ranking[::-1]
        ax.barh([c["name"] for c in cands], [max(c["likelihood_ratio"], 1e-2) for c in cands],
                color=["C3" if c["significant"] else "C0" for c in cands])
        ax.axvline(threshold, color="k", ls="--", lw=0.8, label=f"significance ({threshold:g})")
        ax.set_xscale("log")
        ax.set_xlabel("likelihood ratio")
        ax.set_title(f"step {k}: beside " + (", ".join(check.selected[:k - 1]) or "the fitted parameters"),
                     fontsize=9)
    axes[0, 0].legend(fontsize=8)
    save_png(fig, path, dpi=90)


def plot_design(card, info, reference, reference_name: str, path):
    """A designed card's strokes, and its predicted relative std against the reference card's."""
    t = np.linspace(0.0, card.duration_s, int(card.duration_s * 50) + 1)
    dl, dr = card.inputs(t)
    fig, (a, b) = figure((10, 6.5), 2, 1)
    a.plot(t, dl, label="delta_l")
    a.plot(t, dr, label="delta_r")
    a.set_xlabel("t [s]")
    a.set_ylabel("stroke [m]")
    a.set_title(f"card '{card.name}': {card.about}", fontsize=9)
    a.legend(fontsize=8)
    ours, theirs = info.relative_std(), reference.relative_std()
    x = np.arange(len(info.names))
    b.bar(x - 0.2, [theirs[n] for n in info.names], 0.4, label=f"card {reference_name}")
    b.bar(x + 0.2, [ours[n] for n in info.names], 0.4, label=card.name)
    b.set_xticks(x, info.names, rotation=45, fontsize=8)
    b.set_yscale("log")
    b.set_ylabel("predicted CR std / |value|")
    b.legend(fontsize=8)
    save_png(fig, path, dpi=90)
