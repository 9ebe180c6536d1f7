"""The demo's report.md (``alexcore demo``): the trim, the modes about it, the fit of the chosen
parameters against their truth, the hold-out validation, and the sim-to-real gap: what the blind
diagnosis named and what carrying it does to the fit."""
from __future__ import annotations


def demo_report(trim, modes, fit, names, offset: float, truth: dict, gap: dict | None, wall_s: float) -> str:
    """The report as Markdown: trim (a TrimState), modes (trim_modes), fit (a FlightFit of the
    parameters names from start values offset by the relative offset; std: its corrected
    Cramer-Rao bound, fit.json's), truth (the true values),
    gap (the demo's gap step: true effects, the diagnosis report, the fits without and with)."""
    lines = ["# alexcore demo report", "",
             f"Trim: airspeed {trim.airspeed:.2f} m/s, horizontal {trim.horizontal_speed:.2f} m/s, "
             f"sink {trim.sink_rate:.2f} m/s, L/D {trim.glide_ratio:.2f}, alpha {trim.alpha * 57.2958:.1f} deg", "",
             "## Modes about trim", "", "| f [Hz] | damping | label |", "|---|---|---|"]
    lines += [f"| {m['freq_hz']:.3f} | {m['damping']:.3f} | {m['label']} |" for m in modes if m["freq_hz"] > 0]
    lines += ["", f"## Fit of {len(names)} parameters (start +{100 * offset:.0f} %), card A; hold-out card B", "",
              "| parameter | truth | estimate | std | error / std |", "|---|---|---|---|---|"]
    for n, e in fit.result.parameters.items():
        lines.append(f"| {n} | {truth[n]:.5g} | {e.value:.5g} | {e.std:.3g} | {(e.value - truth[n]) / e.std:+.2f} |")
    lines += ["", f"Cost {fit.result.cost_initial:.6g} -> {fit.result.cost:.6g}; hold-out cost "
                  f"{fit.holdout['cost']:.4f} per sample.", "", "| channel | fit RMS | hold-out RMS | hold-out Theil |",
              "|---|---|---|---|"]
    for c, s in fit.result.channels.items():
        h = fit.holdout["channels"][c]
        lines.append(f"| {c} | {s.rms:.4g} | {h['rms']:.4g} | {h['theil']:.3f} |")
    lines += ["", f"Highly correlated: {', '.join(f'{a}/{b} ({r:+.2f})' for a, b, r in fit.result.highly_correlated) or 'none'}"]
    if gap is not None:
        lines += _gap_section(gap, truth)
    lines += ["", f"Wall time {wall_s:.1f} s.", ""]
    return "\n".join(lines)


def _gap_section(gap: dict, truth: dict) -> list[str]:
    made = "; ".join(f"{e.name} ({', '.join(f'{k} {v:g}' for k, v in e.params.items())})" for e in gap["true"])
    true_params = {(e.name, k): v for e in gap["true"] for k, v in e.params.items()}
    v = gap["report"]["verdict"]
    lines = ["", "## The sim-to-real gap", "",
             f"Training (card A) and hold-out (card B) records flown with {made}, which the model lacks. The "
             f"diagnosis judged every candidate of the library, blind (gap/report.html, gap/diagnosis.json).", "",
             "| step | effect named | step shrink | fitted (truth) |", "|---|---|---|---|"]
    for k, e in enumerate(v["effects"], 1):
        fitted = ", ".join(f"{n} {p['value']:.3g} ± {p['std']:.2g}"
                           + (f" ({true_params[e['effect'], n]:g})" if (e["effect"], n) in true_params else "")
                           for n, p in e["params"].items())
        lines.append(f"| {k} | {e['effect']} | {100 * e['step_shrink']:.1f} % | {fitted} |")
    if not v["effects"]:
        lines.append("| — | none | — | — |")
    lines += ["", f"Hold-out cost shrinks by {100 * v['shrink']:.1f} % in all; what remains is "
                  f"{v['remaining_gap']['ratio']:.2f} × the noise floor"
                  f"{' (a gap remains unexplained)' if v['unexplained'] else ''}.", "",
              "The fit of the training record without and with what the diagnosis named ("
              + "; ".join(f"{label}: {'converged' if f.result.converged else 'not converged'} after "
                          f"{f.result.iterations} iterations" for label, f in gap["fits"].items()) + "):", "",
              "| parameter | truth | without: estimate | error / std | error | with: estimate | error / std | error |",
              "|---|---|---|---|---|---|---|---|"]
    fits = gap["fits"]
    z = {label: {} for label in fits}
    for n in fits["with"].result.parameters:
        row = [f"| {n} | {truth[n]:.5g}"]
        for label in ("without", "with"):
            e = fits[label].result.parameters[n]
            z[label][n] = (e.value - truth[n]) / e.std
            row.append(f"{e.value:.5g} | {z[label][n]:+.2f} | {100 * (e.value - truth[n]) / abs(truth[n]):+.0f} %")
        lines.append(" | ".join(row) + " |")
    within = {label: sum(abs(x) <= 3 for x in zs.values()) for label, zs in z.items()}
    lines += ["", f"Within 3 std of the truth: {within['without']} of {len(z['with'])} without, "
                  f"{within['with']} with."]
    return lines
