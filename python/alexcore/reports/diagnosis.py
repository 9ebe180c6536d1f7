"""The diagnosis as a self-contained HTML page (PNG figures in the style of reports.figures, inlined
as base64): the path from the baseline through each added effect to what remains against the noise
floor (a cost waterfall), where the misfit lies, the candidates of every step, and per step
before/after time series and residual spectra of the channels that hold the misfit."""
from __future__ import annotations

import html

import numpy as np

from ..diagnosis import statistics as st
from .figures import figure, png_data_uri


def _waterfall(report) -> str:
    """Hold-out cost of the baseline, after each selected (or rejected) step, and the noise floor."""
    base = report["baseline"]["holdout_cost"]
    labels, costs, colours = ["baseline"], [base], ["C0"]
    for s in report["steps"]:
        labels.append(f"+ {s['effect']}" + (" (rejected)" if "rejected" in s else ""))
        costs.append(s["gap"]["cost"])
        colours.append("0.6" if "rejected" in s else "C2")
    floor = report["verdict"]["remaining_gap"]["noise_floor"]
    fig, ax = figure((8, 3.4))
    x = np.arange(len(costs))
    low = 0.5 * min(costs + [floor])   # log axis: the baseline's bar starts below everything
    tops = [base] + costs[:-1]
    ax.bar(x, np.array(tops) - np.array(costs), bottom=costs, color=colours, width=0.6)
    ax.bar(x[:1], base - low, bottom=low, color=colours[0], width=0.6)
    for i, c in enumerate(costs):
        ax.text(x[i], c, f"{c:.3g}", ha="center", va="top", fontsize=8)
    ax.axhline(floor, color="k", ls="--", lw=0.8, label=f"noise floor measured in the residuals ({floor:.3g})")
    ax.axhline(1.0, color="0.5", ls=":", lw=0.8, label="stated noise_std (1)")
    ax.set_xticks(x, labels, fontsize=8)
    ax.set_yscale("log")
    ax.set_ylim(low, max(costs) * 1.5)
    ax.set_ylabel("hold-out cost J (log)")
    ax.legend(fontsize=7)
    return png_data_uri(fig, dpi=90)


def _where_figure(where) -> str:
    fig, axes = figure((13, 3.6), 1, 3)
    for ax, key, label in zip(axes, ("channels", "segments", "bands"), ("channel", "maneuver segment", "band [Hz]")):
        items = where[key][:10]
        names = [d["name"] if key != "bands" else f"{d['f_lo_hz']:g}-{d['f_hi_hz']:g}" for d in items]
        ax.barh(range(len(items))[::-1], [d["share"] for d in items], color="C0")
        ax.set_yticks(range(len(items))[::-1], names, fontsize=8)
        ax.set_xlabel(f"share of the hold-out misfit ({label})")
    return png_data_uri(fig, dpi=90)


def _misfit_channels(runs, channels, n=3) -> list[str]:
    """The n channels holding most of the noise-normalised misfit of runs."""
    share = np.nansum(np.vstack(st.z2(runs, channels)), axis=0)
    return [channels[j] for j in np.argsort(-share)[:n]]


def _before_after(before, after, label_before, label_after, channels) -> str:
    """Measured, before and after on the channels where the misfit before lies, and their
    residual spectra (first hold-out record)."""
    show = _misfit_channels(before, channels)
    rec, M, Y0 = before[0]
    Y1 = after[0][2]
    t = rec.t
    fig, axes = figure((13, 2.6 * len(show)), len(show), 2, squeeze=False)
    for i, c in enumerate(show):
        j = channels.index(c)
        ok = ~np.isnan(M[:, j])
        ax = axes[i, 0]
        ax.plot(t[ok], M[ok, j], ".", ms=1, color="0.5", label="measured")
        ax.plot(t, Y0[:, j], lw=0.9, color="C0", label=label_before)
        ax.plot(t, Y1[:, j], lw=0.9, color="C1", label=label_after)
        ax.set_ylabel(c)
        ax = axes[i, 1]
        for k, (Y, name) in enumerate(((Y0, label_before), (Y1, label_after))):
            e = M[:, j] - Y[:, j]
            idx = np.arange(len(e))
            e = np.interp(idx, idx[ok], e[ok])
            f = np.fft.rfftfreq(len(e), t[1] - t[0])
            ax.loglog(f[1:], np.abs(np.fft.rfft(e - e.mean()))[1:] ** 2 + 1e-30, lw=0.8, color=f"C{k}", label=name)
        ax.set_ylabel(f"residual spectrum {c}")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[0, 1].legend(fontsize=7, loc="lower left")
    axes[-1, 0].set_xlabel("t [s] (first hold-out record)")
    axes[-1, 1].set_xlabel("f [Hz]")
    return png_data_uri(fig, dpi=90)


def _candidate_rows(cands) -> str:
    # A refit stopped early (candidates.FarOut) has its values at the stop and no std.
    at = lambda c: " at the stop" if c.get("stopped") else ""
    cost = lambda c: "" if c["holdout_cost"] is None else f"{c['holdout_cost']:.4g}{at(c)}"
    std = lambda p: "" if p["std"] is None else f" ± {p['std']:.2g}"
    note = lambda c: (c.get("error") or c.get("skipped") or "; ".join(
        c.get("implausible", []) + (["refit not converged within its iteration budget (values at its end)"]
                                    if c.get("converged") is False and not c.get("stopped") else [])))
    return "".join(
        f"<tr><td>{html.escape(c['effect'])}</td><td>{cost(c)}</td><td>{c['step_shrink']:+.3f}{at(c)}</td>"
        f"<td>{'yes' if c['significant'] else 'no'}</td><td>{'yes' if c.get('plausible') else 'no'}</td><td>"
        + html.escape(", ".join(f"{k} = {p['value']:.4g}{std(p)}" for k, p in c.get("params", {}).items()))
        + "</td><td>" + html.escape(note(c))
        + "</td></tr>"
        for c in cands)


def _verdict_text(report) -> str:
    v = report["verdict"]
    named = ", then ".join(f"{e['effect']} (cumulative shrink {100 * e['shrink']:.1f} %)" for e in v["effects"])
    gap = v["remaining_gap"]
    text = (f"<b>Effects:</b> {html.escape(named) or 'none'}. Hold-out cost {report['baseline']['holdout_cost']:.4g} → "
            f"{v['remaining_cost']:.4g} ({100 * v['shrink']:.1f} % less); the noise floor measured in the residuals is "
            f"{gap['noise_floor']:.4g}, the remaining cost {gap['ratio']:.3f} × it (lower bootstrap bound "
            f"{gap['ratio_lower']:.3f}). ")
    if v["unexplained"]:
        text += "<b>A gap remains that no candidate of the library explains.</b>"
    return text


def write_html(diagnosis, path) -> None:
    report, series, channels = diagnosis.report, diagnosis.series, diagnosis.channels
    steps_html = ""
    keys = list(series)
    for i, s in enumerate(report["steps"]):
        before, after = keys[i], keys[i + 1]
        status = f" — rejected: {html.escape(s['rejected'])}" if "rejected" in s else ""
        steps_html += (f"<h3>Step {s['step']}: {html.escape(s['effect'])} (step shrink {s['step_shrink']:+.3f}){status}</h3>"
                       f"<table><tr><th>candidate</th><th>hold-out cost</th><th>step shrink</th><th>significant</th>"
                       f"<th>plausible</th><th>fitted</th><th>note</th></tr>{_candidate_rows(s['candidates'])}</table>"
                       f"<img src=\"{_before_after(series[before], series[after], before, after, channels)}\" width=\"100%\">")
    if not report["steps"]:
        steps_html = ("<p>No candidate is significant.</p><table><tr><th>candidate</th><th>hold-out cost</th>"
                      "<th>step shrink</th><th>significant</th><th>plausible</th><th>fitted</th><th>note</th></tr>"
                      f"{_candidate_rows(report['candidates'])}</table>")
    remaining = ""
    if report["verdict"]["unexplained"]:
        res = report["verdict"]["residuals"]
        rows = "".join(f"<tr><td>{c}</td><td>{r['lag1_autocorrelation']:.2f}</td><td>{r['input_correlation']:.2f}</td>"
                       f"<td>{r['character']}</td><td>{report['verdict']['input_driven']['channels'][c]:.2f}</td></tr>"
                       for c, r in res.items())
        remaining = (f"<h2>Where the unexplained gap lies</h2><img src=\"{_where_figure(report['verdict']['where'])}\" "
                     f"width=\"100%\"><table><tr><th>channel</th><th>lag-1 autocorrelation</th><th>correlation with "
                     f"the asymmetric input</th><th>character</th><th>input-driven share</th></tr>{rows}</table>")
    skipped = "".join(f"<li>{html.escape(n)}: {html.escape(w)}</li>" for n, w in report["skipped_candidates"].items())
    page = f"""<!DOCTYPE html><html><head><meta charset="utf-8"><title>alexcore diagnosis</title>
<style>body{{font-family:sans-serif;max-width:1300px;margin:2em auto}}table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:3px 8px;font-size:13px}}</style></head><body>
<h1>Sim-to-real gap diagnosis</h1>
<p>{_verdict_text(report)} Judged channels: {', '.join(channels)}. Wall time {report['wall_s']:.0f} s.</p>
{f'<p>Candidates skipped:</p><ul>{skipped}</ul>' if skipped else ''}
<h2>From the baseline to what remains</h2><img src="{_waterfall(report)}" width="60%">
<h2>Where the baseline's misfit lies</h2><img src="{_where_figure(report['where'])}" width="100%">
<h2>Steps</h2>{steps_html}
{remaining}
</body></html>"""
    path.write_text(page)


def write_diagnosis(diagnosis, out) -> tuple:
    """OUT/diagnosis.json and OUT/report.html, both whole or neither; returns their paths."""
    from ..atomic import atomic_outputs
    paths = (out / "diagnosis.json", out / "report.html")
    with atomic_outputs(*paths) as (js, page):
        write_html(diagnosis, page)
        js.write_text(diagnosis.to_json())
    return paths
