"""Where a diagnosis step's time goes: each part of one step of `alexcore diagnose` on a dev pair run
alone, one after the other on one core (CPU seconds, so a shared machine's load matters less than
for the whole process): the baseline fit, the baseline's input-driven share, the turbulence filter
(with its likelihood evaluations) and every candidate's refit (with its Levenberg-Marquardt
iterations, rejected trial steps included, and whether it was stopped early). --on-top-of
EFFECT,...: the refits of the step after those effects were selected (each refitted and judged in
turn first), as the stepwise selection does. docs/diagnosis.md ("Where the time goes") has the numbers.
    PYTHONPATH=python ALEXCORE_SHARED=/work/shared python3 bench/profile_diagnosis.py actuator_lag
    PYTHONPATH=python ALEXCORE_SHARED=/work/shared python3 bench/profile_diagnosis.py two_effects --on-top-of steady_wind
"""
import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from conftest import SHARED  # noqa: E402

from alexcore.diagnosis import candidates as cd  # noqa: E402
from alexcore.diagnosis import statistics as st  # noqa: E402
from alexcore.diagnosis.channels import applicable, judged_channels  # noqa: E402
from alexcore.diagnosis.settings import ALL_EFFECTS  # noqa: E402
from alexcore.diagnosis.stepwise import _baseline  # noqa: E402
from alexcore.fitting.flight_fit import _records  # noqa: E402

DEV = SHARED / "flight-data/dev"


def timed(label, f, *args):
    t0, c0 = time.perf_counter(), time.process_time()
    out = f(*args)
    print(f"{label:<40} {time.process_time() - c0:6.1f} s CPU {time.perf_counter() - t0:6.1f} s wall", flush=True)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("pair")
    ap.add_argument("--on-top-of", default="")
    args = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.1f}")
    train, holdout = _records([DEV / f"dev_{args.pair}_train"]), _records([DEV / f"dev_{args.pair}_holdout"])
    channels = judged_channels(train, holdout, None)
    names, _ = applicable(ALL_EFFECTS, channels, train + holdout)
    model, _ = timed("baseline fit and its simulations", _baseline, train, holdout, channels, lambda m: None)
    blks = st.blocks(model.holdout, channels)
    timed("input-driven share of the baseline", lambda: model.input_driven)
    for name in filter(None, args.on_top_of.split(",")):
        out = cd.refit(name, model.effects, train, holdout, model.fitted, channels, 1)
        model = cd.judge(name, out, model, blks, channels)[1]
    if not model.effects and "turbulence" in names:
        entry, _ = timed("turbulence filter", cd.turbulence, model, blks, channels, lambda m: None)
        print(f"  not run: {entry['skipped']}" if "skipped" in entry else
              f"  {entry['likelihood_evaluations']} likelihood evaluations by L-BFGS-B (Hessian aside)")
    for name in names:
        if name == "turbulence" or name in model.effects:
            continue
        out = timed(f"refit {name}", cd.refit, name, model.effects, train, holdout, model.fitted, channels, 1)
        print(f"  {out['iterations']} iterations, {out['rejected']} rejected"
              f"{'; ' + out['stopped'] if out['stopped'] else ''}")


if __name__ == "__main__":
    main()
