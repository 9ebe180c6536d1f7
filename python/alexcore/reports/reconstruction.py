"""The figure of a flight-path reconstruction (in the style of reports.figures): track, ground
velocity, wind, airspeed and heading offset, corrected IMU against measured."""
from __future__ import annotations

import numpy as np

from ..reconstruction.flight_path import CHANNELS
from .figures import figure, save_png


def plot_reconstruction(result, measured, path) -> None:
    """result: a Reconstruction; measured: the record's channels with the reconstruction's t."""
    s, ch, t = result.states, result.channels, result.channels["t"]
    fig, ax = figure((12, 10), 3, 2)
    a = ax[0, 0]
    a.plot(measured["y_e"], measured["x_n"], ".", ms=1, color="0.6", label="GPS")
    a.plot(ch["y_e"], ch["x_n"], "C0", lw=1, label="reconstructed")
    a.set(xlabel="y_e [m]", ylabel="x_n [m]", title="track", aspect="equal")
    a.legend()
    a = ax[0, 1]
    for c, col in (("vn", "C0"), ("ve", "C1"), ("vd", "C2")):
        a.plot(t, measured[c], ".", ms=1, color=col, alpha=0.3)
        a.plot(t, ch[c], col, lw=1, label=c)
    a.set(xlabel="t [s]", ylabel="[m/s]", title="ground velocity: GPS (dots) vs reconstructed")
    a.legend()
    a = ax[1, 0]
    for c, col in (("wind_n", "C0"), ("wind_e", "C1")):
        a.plot(t, s[c], col, label=c)
        a.fill_between(t, s[c] - s["std_" + c], s[c] + s["std_" + c], color=col, alpha=0.2)
    a.set(xlabel="t [s]", ylabel="[m/s]",
          title=f"wind {result.wind['speed']:.2f} m/s from {result.wind['from_deg']:.0f} deg (±1σ)")
    a.legend()
    a = ax[1, 1]
    a.plot(t, s["airspeed"], "C0", label="airspeed V_a [m/s]")
    a.fill_between(t, s["airspeed"] - s["std_airspeed"], s["airspeed"] + s["std_airspeed"], color="C0", alpha=0.2)
    a.set(xlabel="t [s]", ylabel="[m/s]", title="airspeed and heading offset")
    b = a.twinx()
    b.plot(t, np.degrees(s["heading_offset"]), "C3", lw=1)
    b.set_ylabel("heading offset [deg]", color="C3")
    for a, cols, unit, what in ((ax[2, 0], CHANNELS["gyro"], "rad/s", "rates"),
                                (ax[2, 1], CHANNELS["accel"], "m/s²", "specific force")):
        for c, col in zip(cols, ("C0", "C1", "C2")):
            a.plot(t, measured[c], color=col, lw=0.5, alpha=0.4)
            a.plot(t, ch[c], col, lw=1, label=c)
        a.set(xlabel="t [s]", ylabel=f"[{unit}]", title=f"{what}: measured (pale) vs corrected")
        a.legend()
    fig.suptitle(f"flight-path reconstruction of {result.name}")
    save_png(fig, path, dpi=90)
