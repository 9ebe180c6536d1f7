"""Dryden turbulence (in the style of reports.figures): the spectrum of a long realisation of the
core's gust series against the Dryden spectra (docs/sensors.md)."""
from __future__ import annotations

from pathlib import Path

from .. import _core
from ..records.sensors import dryden_psd
from .figures import figure, save_png


def plot_turbulence_spectra(path, w20_ms: float = 7.7, altitude_m: float = 900.0, airspeed_ms: float = 10.7,
                            dt: float = 0.1, duration: float = 2.0e5, seed: int = 0) -> Path:
    """PNG: Welch PSD of a long turbulence_series realisation against the Dryden spectra, per component."""
    from scipy import signal
    g = _core.turbulence_series(w20_ms, altitude_m, airspeed_ms, dt, duration, int(seed))
    s = _core.dryden_scales(w20_ms, altitude_m)
    fig, axes = figure((10, 3.6), 1, 3)
    for j, (ax, name) in enumerate(zip(axes, "uvw")):
        f, S = signal.welch(g[:, j], fs=1 / dt, nperseg=2**14)
        f, S = f[1:], S[1:]
        ax.loglog(f, S, lw=0.8, label=f"realisation (std {g[:, j].std():.3f} m/s)")
        ax.loglog(f, dryden_psd(f, s["sigma"][j], s["length"][j], airspeed_ms, j > 0), "k--", label=(
            f"Dryden: σ {s['sigma'][j]:.3f} m/s, L {s['length'][j]:.0f} m"))
        ax.set(title=f"gust {name}", xlabel="f [Hz]", ylabel="PSD [(m/s)²/Hz]")
        ax.legend(fontsize=7)
    fig.suptitle(f"Dryden turbulence, W20 {w20_ms:g} m/s, h {altitude_m:g} m, V {airspeed_ms:g} m/s, seed {seed}")
    return save_png(fig, path, dpi=110)
