"""The demo's report.md (``alexcore demo``): the trim, the modes about it, the fit of the chosen
parameters against their truth, the hold-out validation."""
from __future__ import annotations


def demo_report(trim, modes, fit, names, offset: float, truth: dict, wall_s: float) -> str:
    """The report as Markdown: trim (a TrimState), modes (trim_modes), fit (a FlightFit of the
    parameters names from start values offset by the relative offset), truth (the true values)."""
    lines = ["# alexcore demo report", "",
             f"Trim: airspeed {trim.airspeed:.2f} m/s, horizontal {trim.horizontal_speed:.2f} m/s, "
             f"sink {trim.sink_rate:.2f} m/s, L/D {trim.glide_ratio:.2f}, alpha {trim.alpha * 57.2958:.1f} deg", "",
             "## Modes about trim", "", "| f [Hz] | damping | label |", "|---|---|---|"]
    lines += [f"| {m['freq_hz']:.3f} | {m['damping']:.3f} | {m['label']} |" for m in modes if m["freq_hz"] > 0]
    lines += ["", f"## Fit of {len(names)} parameters (start +{100 * offset:.0f} %), card A; hold-out card B", "",
              "| parameter | truth | estimate | CR std | error / std |", "|---|---|---|---|---|"]
    for n, e in fit.result.parameters.items():
        lines.append(f"| {n} | {truth[n]:.5g} | {e.value:.5g} | {e.std:.3g} | {(e.value - truth[n]) / e.std:+.2f} |")
    lines += ["", f"Cost {fit.result.cost_initial:.6g} -> {fit.result.cost:.6g}; hold-out cost "
                  f"{fit.holdout['cost']:.4f} per sample.", "", "| channel | fit RMS | hold-out RMS | hold-out Theil |",
              "|---|---|---|---|"]
    for c, s in fit.result.channels.items():
        h = fit.holdout["channels"][c]
        lines.append(f"| {c} | {s.rms:.4g} | {h['rms']:.4g} | {h['theil']:.3f} |")
    lines += [f"", f"Highly correlated: {', '.join(f'{a}/{b} ({r:+.2f})' for a, b, r in fit.result.highly_correlated) or 'none'}",
              "", f"Wall time {wall_s:.1f} s.", ""]
    return "\n".join(lines)
