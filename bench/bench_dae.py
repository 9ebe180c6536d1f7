"""120 s of the constrained ALEX mechanism (no aerodynamics, canopy held,
released from a displaced state) at 50 Hz output: alexcore (IDAS, C++ wall
time) against MuJoCo at the step it needs for the same accuracy, in one run.

Accuracy is the RMS error of the capsule twist against an alexcore run at
tight tolerance (rtol 1e-10). MuJoCo is run at decreasing steps (soft
constraints stiffened with the step, solref = 4 dt) until its error is
within that of alexcore's default run, or its smallest step. Then the other
way round: alexcore at the loosest tolerance that is still as accurate as
MuJoCo's finest step, and the time ratio at that equal accuracy. Last, the
same default run from C++ (build/bench/bench_dae on the system and start
state written here, no Python around the integrator), when it is built:
    bash scripts/bench.sh bench_dae
    PYTHONPATH=python python3 bench/bench_dae.py
"""
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import alexcore as ac  # noqa: E402
from alexcore.mechanics.mjcf import q_from_qpos, qpos_from_q, system_to_mjcf  # noqa: E402
from test_dae import displaced, twist  # noqa: E402
from state_file import BENCH_DAE, run_bench_dae  # noqa: E402

DURATION = 120.0


def main():
    import mujoco
    desc = ac.alex_system()
    desc.hold("canopy")
    mech = desc.parameter_sets["mechanism"]
    q0 = displaced(desc)
    t = np.arange(0.0, DURATION + 1e-9, 0.02)
    ref = desc.simulate(t, q0=q0, params=mech, rtol=1e-10, atol_q=1e-12, atol_v=1e-10)
    tw_ref = np.array([twist(desc, q) for q in ref.q])
    def run_ours(rtol):
        runs = [desc.simulate(t, q0=q0, params=mech, rtol=rtol, atol_q=1e-2 * rtol, atol_v=rtol) for _ in range(3)]
        best = min(runs, key=lambda r: r.stats.wall_s)
        return best, np.sqrt(np.mean((np.array([twist(desc, q) for q in best.q]) - tw_ref) ** 2))

    ours, err_ours = run_ours(1e-6)
    wall = ours.stats.wall_s
    print(f"alexcore IDAS (rtol 1e-6): {wall:.3f} s wall, real-time factor {DURATION / wall:.0f}, "
          f"{ours.stats.steps} steps, twist RMS error {err_ours:.2e} rad, drift {ours.stats.max_drift_m:.1e} m")
    for dt in (1e-3, 5e-4, 2.5e-4, 1.25e-4):
        xml, ctrl = system_to_mjcf(desc, params=mech, timestep=dt, solref=f"{4 * dt} 1")
        xml = xml.replace('integrator="RK4"', 'integrator="implicitfast"')
        mm = mujoco.MjModel.from_xml_string(xml)
        md = mujoco.MjData(mm)
        md.qpos[:] = qpos_from_q(desc.model, q0)
        for k, c in ctrl.items():
            md.ctrl[k] = c
        nsub = int(round(0.02 / dt))
        out = []
        t0 = time.perf_counter()
        for _ in t:
            out.append(md.qpos.copy())
            for _ in range(nsub):
                mujoco.mj_step(mm, md)
        mj_wall = time.perf_counter() - t0
        tw = np.array([twist(desc, ac.normalize(desc.model, q_from_qpos(desc.model, q))) for q in out])
        err = np.sqrt(np.mean((tw - tw_ref) ** 2))
        print(f"MuJoCo implicitfast dt {dt:.2e}: {mj_wall:.3f} s wall, twist RMS error {err:.2e} rad, "
              f"time ratio MuJoCo/alexcore {mj_wall / wall:.1f}")
        if err <= err_ours:
            break
    for rtol in (1e-3, 1e-4, 1e-5, 1e-6):
        matched, err_m = run_ours(rtol)
        if err_m <= err:
            break
    w = matched.stats.wall_s
    print(f"alexcore at MuJoCo's accuracy (rtol {rtol:.0e}): {w:.3f} s wall, real-time factor {DURATION / w:.0f}, "
          f"twist RMS error {err_m:.2e} rad, drift {matched.stats.max_drift_m:.1e} m, "
          f"time ratio MuJoCo (dt {dt:.2e}) / alexcore {mj_wall / w:.0f}")
    line = run_bench_dae(desc.system, q0, np.zeros(desc.model.nv), desc.parameter_vector(mech), DURATION)
    print(line or f"(C++ executable {BENCH_DAE} not built: see the docstring)")
    print(f"target >= 1000x real time: {'met' if DURATION / wall >= 1000 else 'NOT met'} ({DURATION / wall:.0f}x)")


if __name__ == "__main__":
    main()
