"""The diagnosis as a self-contained HTML page (PNG figures inlined as base64):
where the misfit lies, the candidates, before/after time series and residual
spectra of the top candidates."""
from __future__ import annotations

import base64
import html
import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def _where_figure(where) -> str:
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for ax, key, label in zip(axes, ("channels", "segments", "bands"), ("channel", "maneuver segment", "band [Hz]")):
        items = where[key][:10]
        names = [d["name"] if key != "bands" else f"{d['f_lo_hz']:g}-{d['f_hi_hz']:g}" for d in items]
        ax.barh(range(len(items))[::-1], [d["share"] for d in items], color="C0")
        ax.set_yticks(range(len(items))[::-1], names, fontsize=8)
        ax.set_xlabel(f"share of the hold-out misfit ({label})")
    fig.tight_layout()
    return _png(fig)


def _series_figure(report, channels, top) -> str:
    runs = report["_series"]
    rec, M, Y0 = runs["baseline"][0]
    show = [c for c in ("psi_rel", "r", "ym", "vn") if c in channels][:3]
    fig, axes = plt.subplots(len(show), 2, figsize=(13, 2.6 * len(show)), squeeze=False)
    t = rec.t
    for i, c in enumerate(show):
        j = channels.index(c)
        ax = axes[i, 0]
        ok = ~np.isnan(M[:, j])
        ax.plot(t[ok], M[ok, j], ".", ms=1, color="0.5", label="measured")
        ax.plot(t, Y0[:, j], lw=0.9, color="C0", label="baseline")
        for k, name in enumerate(top):
            ax.plot(t, runs[name][0][2][:, j], lw=0.9, color=f"C{k + 1}", label=f"with {name}")
        ax.set_ylabel(c)
        ax = axes[i, 1]
        for k, name in enumerate(["baseline"] + top):
            e = M[:, j] - runs[name][0][2][:, j]
            idx = np.arange(len(e))
            e = np.interp(idx, idx[ok], e[ok])
            f = np.fft.rfftfreq(len(e), t[1] - t[0])
            ax.loglog(f[1:], np.abs(np.fft.rfft(e - e.mean()))[1:] ** 2 + 1e-30, lw=0.8, color=f"C{k}",
                      label=name)
        ax.set_ylabel(f"|residual spectrum| {c}")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[0, 1].legend(fontsize=7, loc="lower left")
    axes[-1, 0].set_xlabel("t [s] (first hold-out record)")
    axes[-1, 1].set_xlabel("f [Hz]")
    fig.tight_layout()
    return _png(fig)


def write_html(report: dict, path, channels) -> None:
    top = [c["effect"] for c in report["candidates"] if c.get("holdout_cost") is not None
           and c["effect"] in report["_series"]][:2]
    v = report["verdict"]
    cost = lambda c: "" if c["holdout_cost"] is None else f"{c['holdout_cost']:.4g}"
    rows = "".join(
        f"<tr><td>{html.escape(c['effect'])}</td><td>{cost(c)}"
        f"</td><td>{c['shrink']:+.3f}</td><td>{'yes' if c['significant'] else 'no'}</td><td>"
        + html.escape(", ".join(f"{k} = {p['value']:.4g} ± {p['std']:.2g}" for k, p in c.get("params", {}).items()))
        + "</td><td>" + html.escape(", ".join(f"{k} {s:+.1f}σ" for k, s in c.get("masking_sigma", {}).items()))
        + "</td></tr>" for c in report["candidates"])
    res = "".join(f"<tr><td>{c}</td><td>{r['lag1_autocorrelation']:.2f}</td><td>{r['input_correlation']:.2f}</td>"
                  f"<td>{r['character']}</td></tr>" for c, r in report["residuals"].items())
    page = f"""<!DOCTYPE html><html><head><meta charset="utf-8"><title>alexcore diagnosis</title>
<style>body{{font-family:sans-serif;max-width:1300px;margin:2em auto}}table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:3px 8px;font-size:13px}}</style></head><body>
<h1>Sim-to-real gap diagnosis</h1>
<p><b>Verdict:</b> {html.escape(str(v['effect']))} (hold-out cost shrinks by {100 * v['shrink']:.1f} %).
Baseline hold-out cost {report['baseline']['holdout_cost']:.4g} (1 = sensor noise only).
Wall time {report['wall_s']:.0f} s.</p>
<h2>Where the misfit lies</h2><img src="{_where_figure(report['where'])}" width="100%">
<h2>Candidates (refitted on the training records, judged on the hold-out records)</h2>
<table><tr><th>effect</th><th>hold-out cost</th><th>shrink</th><th>significant</th><th>fitted</th>
<th>shift of the nominal parameters</th></tr>{rows}</table>
<h2>Hold-out residuals of the baseline</h2><table><tr><th>channel</th><th>lag-1 autocorrelation</th>
<th>correlation with the asymmetric input</th><th>character</th></tr>{res}</table>
<h2>Before and after</h2><img src="{_series_figure(report, channels, top)}" width="100%">
</body></html>"""
    path.write_text(page)
