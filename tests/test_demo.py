"""The main job (README's first command): `alexcore demo` simulates, fits and validates on the
built-in model, then diagnoses blind the gap of records flown with an effect the model lacks and
fits them without and with what it named."""
import json
import re

from alexcore.cli import main


def test_demo_writes_the_report_with_the_fit_and_the_gap(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--params", "Cnda,Cnr,c_rot_load"]) == 0
    report = (out / "report.md").read_text()
    for heading in ("## Modes about trim", "## Fit of 3 parameters", "## The sim-to-real gap"):
        assert heading in report
    for name in ("fit.json", "fit.png", "modes.json", "train.csv", "holdout.csv", "gap_train.csv",
                 "gap_holdout.truth.json", "gap/report.html"):
        assert (out / name).stat().st_size > 0, name
    verdict = json.loads((out / "gap" / "diagnosis.json").read_text())["verdict"]
    assert [e["effect"] for e in verdict["effects"]] == ["actuator_lag"]   # data/demo.toml flies it
    lag = verdict["effects"][0]["params"]
    assert abs(lag["tau_s"]["value"] - 0.3) < 0.05 and abs(lag["delay_s"]["value"] - 0.1) < 0.05
    # The fit carrying the diagnosed lag is within 3 std of the truth everywhere, and says so.
    within = re.search(r"Within 3 std of the truth: (\d+) of (\d+) without, (\d+) with\.", report)
    assert within and within[3] == within[2] == "3", within
