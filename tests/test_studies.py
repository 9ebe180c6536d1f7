"""The studies' measures on made-up flights (no simulator): switch shares, doubling ranking, rigid
vs flexible heading-rate figures, plots and tables written."""
import math

import numpy as np
import pandas as pd
import pytest

from alexcore.mechanics import studies
from alexcore.mechanics.studies import NOMINAL, RIGID, Run
from alexcore.records.cards import load_card
from alexcore.reports.studies import plot_doubling, plot_switches

T = np.arange(0, 25.0 + 1e-9, 0.02)


def _run(label, psi_rel, ym=None, xm=None, rate=None):
    ym = 0.5 * psi_rel if ym is None else ym
    xm = 0.1 * psi_rel if xm is None else xm
    rate = np.zeros_like(T) if rate is None else rate
    heading = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(T))])
    return Run(label, T, {"psi_rel": psi_rel, "ym": ym, "xm": xm}, heading, rate, 0.1)


def test_switch_shares_are_the_contributions_rms():
    a = 0.2 * np.sin(2 * np.pi * 0.3 * T)                 # the part the control line carries
    b = 0.05 * np.sin(2 * np.pi * 1.1 * T)                # the part the yaw moment carries
    runs = {NOMINAL: _run(NOMINAL, a + b), "without sw_control_line": _run("x", b),
            "without sw_yaw_moment": _run("y", a)}
    table = studies.switch_table(runs, ["sw_control_line", "sw_yaw_moment"])
    rows = table.set_index("switch")
    rms = lambda x: np.sqrt(np.mean(x ** 2))
    assert rows.loc["sw_control_line", "share"] == pytest.approx(rms(a) / rms(a + b))
    assert rows.loc["sw_yaw_moment", "share"] == pytest.approx(rms(b) / rms(a + b))
    assert rows.loc["sw_control_line", "share_normalised"] == pytest.approx(rms(a) / (rms(a) + rms(b)))
    assert rows.loc["sw_control_line", "peak_contribution_deg"] == pytest.approx(math.degrees(np.abs(a).max()))
    assert rows.loc["(nominal)", "rms_without_deg"] == pytest.approx(math.degrees(rms(a + b)))


def test_doubling_ranks_by_mean_relative_change():
    base = np.sin(2 * np.pi * 0.3 * T)
    runs = {NOMINAL: _run(NOMINAL, base), "2x Cnda": _run("c", 1.5 * base), "2x Clp": _run("p", 1.1 * base),
            "2x CL0": _run("l", base, xm=0.3 * base)}
    table = studies.doubling_table(runs, {"Cnda": 0.07, "Clp": -0.84, "CL0": 0.3}, ["Clp", "CL0", "Cnda"])
    assert list(table["parameter"]) == ["CL0", "Cnda", "Clp"]
    assert list(table["rank"]) == [1, 2, 3]
    cnda = table.set_index("parameter").loc["Cnda"]
    assert cnda["d_psi_rel"] == pytest.approx(0.5) and cnda["d_ym"] == pytest.approx(0.5)
    assert table.set_index("parameter").loc["CL0", "d_xm"] == pytest.approx(2.0)


def test_rigid_table_overshoot_and_settling():
    card = load_card("standard")
    on, hold_end, off = studies._pulse_times(card)
    assert (on, hold_end, off) == (5.0, 8.5, 9.0)
    steady = math.radians(15.0)
    # flexible: overshoot 40 % decaying in the hold, and a decaying oscillation after the release
    flex = np.where((T >= on) & (T < off), steady * (1 + 0.4 * np.exp(-(T - on) / 0.5)), 0.0)
    flex += np.where(T >= off, steady * np.exp(-(T - off) / 1.0) * np.cos(2 * np.pi * 0.3 * (T - off)), 0.0)
    rigid = np.where((T >= on) & (T < off), steady, 0.0)
    runs = {NOMINAL: _run(NOMINAL, 0.1 * np.sin(T), rate=flex), RIGID: _run(RIGID, 0 * T, rate=rigid)}
    table = studies.rigid_table(runs, card).set_index("model")
    assert table.loc["flexible", "overshoot"] == pytest.approx(0.4, abs=0.02)
    assert table.loc["rigid", "overshoot"] == pytest.approx(0.0, abs=1e-9)
    assert table.loc["rigid", "settling_s"] == 0.0
    assert 1.5 < table.loc["flexible", "settling_s"] < 4.0        # e^-t/1 below 5 % near 3 s
    assert table.loc["flexible", "steady_rate_deg_s"] == pytest.approx(15.0, rel=0.01)


def test_tables_and_plots_are_written(tmp_path):
    base = np.sin(T)
    runs = {NOMINAL: _run(NOMINAL, base), "without sw_control_line": _run("x", 0.2 * base),
            "2x Cnda": _run("c", 1.2 * base)}
    sw = studies.switch_table(runs, ["sw_control_line"])
    dbl = studies.doubling_table(runs, {"Cnda": 0.07}, ["Cnda"])
    for name, table in (("switches", sw), ("doubling", dbl)):
        csv, md = studies._write_table(table, tmp_path, name)
        back = pd.read_csv(csv)
        assert list(back.columns) == list(table.columns) and len(back) == len(table)
        assert md.read_text().startswith("| " + " | ".join(table.columns))
    for path in (plot_switches(runs, sw, tmp_path / "switches.png"), plot_doubling(dbl, tmp_path / "doubling.png")):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unknown_study_is_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown study 'modes'"):
        studies.run_study("modes", tmp_path)
