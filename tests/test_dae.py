"""The constrained ALEX mechanism on IDAS: drift, energy, peers (MuJoCo),
bad constraint definitions, failure handling, rigid switch, equilibrium and modes."""
import numpy as np
import pytest

import alexcore as ac
from alexcore.mechanics.modes import modes, suspended_equilibrium

ZERO_DAMPING = dict(damp_harness=0.0, damp_riser=0.0, damp_lines=0.0, damp_canopy_hinge=0.0)
# The mechanism alone: every aerodynamic contribution switched off.
NO_AERO = ac.alex_system().parameter_sets["mechanism"]


def inputs_zero(system, t_end=1000.0):
    n = len(system.input_names)
    return ac.InputTable(list(system.input_names), np.array([0.0, t_end]), np.zeros((2, n)))


def displaced(desc, perturbation=(("harness_l", 0, 0.15), ("harness_r", 0, 0.15), ("lines_l", 2, 0.1))):
    m = desc.model
    dv = np.zeros(m.nv)
    for name, dof, val in perturbation:
        dv[m.body(m.body_index(name))["idx_v"] + dof] = val
    q = ac.integrate(m, ac.neutral(m), dv)
    return ac._core.consistent_state(desc.system, desc.parameter_vector(), inputs_zero(desc.system), 0.0, q,
                                     np.zeros(m.nv)).q


def held_alex():
    desc = ac.alex_system()
    desc.hold("canopy")
    return desc


def twist(desc, q):
    m = desc.model
    d = m.create_data()
    ac.forward_kinematics(m, d, q)
    R0, _ = d.oMi[m.body_index("capsule")]
    Rc, _ = d.oMi[m.body_index("canopy")]
    Rr = R0.T @ Rc
    return np.arctan2(Rr[1, 0], Rr[0, 0])


def test_alex_table3_structure():
    desc = ac.alex_system()
    assert desc.system.constraint_names == ["canopy_lines_r", "shoulder_strap", "slider"]
    assert desc.system.constraint_rows == [5, 1, 1]
    assert desc.model.nv - desc.system.n_constraint_rows == 12   # degrees of freedom of the mechanism
    assert {"control_line_l", "control_line_r"} <= set(desc.system.force_names)


def test_the_trajectory_is_typed_and_read_only():
    """simulate returns the bound C++ Trajectory: read-only fields, one row per sample, the
    multipliers as constraint_forces, the counters as SimulationStats (to_dict in field order)."""
    desc = ac.alex_system()
    r = desc.simulate([0.0, 0.1, 0.2], params=NO_AERO)
    assert isinstance(r, ac.Trajectory)
    assert r.q.shape == (3, desc.model.nq) and r.vdot.shape == (3, desc.model.nv)
    assert r.constraint_forces.shape == (3, desc.system.n_constraint_rows) and r.sensitivities == []
    assert list(r.stats.to_dict()) == ["steps", "residual_evals", "jacobian_evals", "error_test_fails",
                                       "nonlinear_fails", "wall_s", "max_drift_m", "max_drift_rad"]
    assert r.stats.to_dict()["steps"] == r.stats.steps > 0
    with pytest.raises(AttributeError):
        r.q = np.zeros_like(r.q)


def test_free_fall_and_drift_over_120s():
    """All bodies fall together (internal forces cancel): the centre of mass
    follows g t^2 / 2 exactly; the loop closures hold below 1e-8 m."""
    desc = ac.alex_system()
    t = np.arange(0.0, 120.0 + 1e-9, 0.02)
    r = desc.simulate(t, params=NO_AERO)
    assert r.stats.max_drift_m < 1e-8 and r.stats.max_drift_rad < 1e-8
    m, d = desc.model, desc.model.create_data()
    com_z = []
    for q in r.q[::500]:
        ac.forward_kinematics(m, d, q)
        com_z.append(sum(m.body(i)["mass"] * (d.oMi[i][0] @ m.body(i)["com"] + d.oMi[i][1])[2]
                         for i in range(m.nbodies)) / m.total_mass)
    tt = t[::500]
    assert np.allclose(np.array(com_z) - com_z[0], 0.5 * 9.81 * tt**2, rtol=1e-4, atol=1e-6)  # rtol 1e-6 per step


def test_conservative_case_conserves_energy():
    """Suspended, undamped, no control-line preload: kinetic + gravity + spring
    energy stays constant to the integrator tolerance."""
    desc = held_alex()
    params = NO_AERO | ZERO_DAMPING | dict(F0_ctrl=0.0, stiff_riser_x=0.0)
    q0 = displaced(desc)
    r = desc.simulate(np.arange(0.0, 20.0 + 1e-9, 0.05), q0=q0, params=params, rtol=1e-8, atol_q=1e-10, atol_v=1e-8)
    m, d, p = desc.model, desc.model.create_data(), desc.parameter_vector(params)
    E = np.array([ac.kinetic_energy(m, d, q, v) + ac.potential_energy(m, d, q)
                  + ac._core.potential_of_forces(desc.system, d, 0.0, q, v, np.zeros(2), p) for q, v in zip(r.q, r.v)])
    ke_max = max(ac.kinetic_energy(m, d, q, v) for q, v in zip(r.q, r.v))
    assert ke_max > 0.5                      # it really moves
    assert np.ptp(E) < 1e-4 * ke_max         # measured: 4e-5 over 120 s at rtol 1e-8
    assert r.stats.max_drift_m < 1e-8


def test_damping_dissipates():
    desc = held_alex()
    r = desc.simulate(np.arange(0.0, 20.0 + 1e-9, 0.1), q0=displaced(desc), params=NO_AERO)
    m, d, p = desc.model, desc.model.create_data(), desc.parameter_vector(NO_AERO)
    E = [ac.kinetic_energy(m, d, q, v) + ac.potential_energy(m, d, q)
         + ac._core.potential_of_forces(desc.system, d, 0.0, q, v, np.zeros(2), p) for q, v in zip(r.q, r.v)]
    assert np.all(np.diff(E) < 1e-6)


@pytest.fixture(scope="module")
def mujoco_runs():
    mujoco = pytest.importorskip("mujoco", reason="mujoco is a test dependency (pip install .[test])")
    from alexcore.mechanics.mjcf import q_from_qpos, qpos_from_q, system_to_mjcf
    desc = held_alex()
    q0 = displaced(desc)
    t = np.arange(0.0, 10.0 + 1e-9, 0.02)
    ours = desc.simulate(t, q0=q0, params=NO_AERO)
    runs = {}
    for dt, solref in [(0.0005, "0.002 1"), (0.00025, "0.001 1")]:
        xml, ctrl = system_to_mjcf(desc, params=NO_AERO, timestep=dt, solref=solref)
        mm = mujoco.MjModel.from_xml_string(xml)
        md = mujoco.MjData(mm)
        md.qpos[:] = qpos_from_q(desc.model, q0)
        for k, c in ctrl.items():
            md.ctrl[k] = c
        out, nsub = [], int(round(0.02 / dt))
        for _ in t:
            out.append(ac.normalize(desc.model, q_from_qpos(desc.model, md.qpos.copy())))
            for _ in range(nsub):
                mujoco.mj_step(mm, md)
        runs[solref] = np.array(out)
    return desc, ours, runs


def test_mujoco_runs_the_same_mechanism(mujoco_runs):
    """Released from a displaced state under gravity, canopy held: capsule twist
    and lateral displacement agree with MuJoCo over ~3 twist periods; the
    remaining difference is MuJoCo's soft constraints (it halves when they are stiffened)."""
    desc, ours, runs = mujoco_runs
    tw = np.array([twist(desc, q) for q in ours.q])
    err = {}
    for solref, qs in runs.items():
        tm = np.array([twist(desc, q) for q in qs])
        err[solref] = np.sqrt(np.mean((tw - tm) ** 2))
        lateral = np.sqrt(np.mean((ours.q[:, 1] - qs[:, 1]) ** 2))
        assert lateral < 0.02 * np.ptp(ours.q[:, 1]), solref
    assert err["0.001 1"] < 0.05 * np.ptp(tw)
    assert err["0.001 1"] < 0.5 * err["0.002 1"]


def test_user_defined_constraint_matches_builtin():
    """The slider as a user-defined g(q) (Python) gives the built-in's trajectory."""
    ref = held_alex()
    q0 = displaced(ref)
    t = np.arange(0.0, 2.0 + 1e-9, 0.1)
    r_ref = ref.simulate(t, q0=q0, params=NO_AERO)
    raw = dict(ref.tree.raw)
    raw["constraint"] = [c for c in raw["constraint"] if c["name"] != "slider"]
    user = ac.load_system(raw)
    user.hold("canopy")
    m = user.model
    d = m.create_data()
    sl, sr = ref.tree.site("slider_l"), ref.tree.site("slider_r")
    bl, br = m.body_index(sl.body), m.body_index(sr.body)
    L = np.linalg.norm(ref.tree.design_frames[sl.body][0] @ sl.p + ref.tree.design_frames[sl.body][1]
                       - ref.tree.design_frames[sr.body][0] @ sr.p - ref.tree.design_frames[sr.body][1])

    def g(q):
        ac.forward_kinematics(m, d, q)
        e = ac.point_position(d, bl, sl.p) - ac.point_position(d, br, sr.p)
        return np.array([0.5 * (e @ e - L * L)])

    def G(q):
        ac.forward_kinematics(m, d, q)
        e = ac.point_position(d, bl, sl.p) - ac.point_position(d, br, sr.p)
        return (e @ (ac.point_jacobian(m, d, bl, sl.p) - ac.point_jacobian(m, d, br, sr.p)))[None, :]

    user.system.add_user_constraint("slider_user", 1, g, G)
    r = user.simulate(t, q0=q0, params=NO_AERO)
    assert np.abs(r.q - r_ref.q).max() < 1e-5


def test_bad_constraints_are_named():
    desc = ac.alex_system()
    b = desc.model.body_index("canopy")
    with pytest.raises(ac.ModelError, match="same body"):
        desc.system.add_element("distance", "bad", dict(body_a=b, point_a=np.zeros(3), body_b=b, point_b=np.ones(3),
                                                        length=1.0))
    # Impossible: a strap of 10 m between points 0.3 m apart on a 1.2 m chain.
    raw = dict(ac.alex_system().tree.raw)
    raw["constraint"] = [dict(c, length=10.0) if c["name"] == "shoulder_strap" else c for c in raw["constraint"]]
    with pytest.raises(ac.ModelError, match="shoulder_strap"):
        ac.load_system(raw).simulate([0.0, 0.1])
    # Redundant: the slider twice.
    desc = ac.alex_system()
    e = next(x for x in desc.elements if x["name"] == "slider")
    desc.add(dict(e, name="slider_again"))
    with pytest.raises(ac.ModelError, match="redundant.*slider"):
        desc.simulate([0.0, 0.1])
    with pytest.raises(ac.ModelFileError, match="unknown site 'nowhere'"):
        raw = dict(ac.alex_system().tree.raw)
        raw["constraint"] = raw["constraint"] + [dict(name="x", type="distance", site_a="nowhere", site_b="strap_l")]
        ac.load_system(raw)


def test_failures_raise_with_time_and_reason():
    desc = ac.alex_system()
    with pytest.raises(ac.SimulationError, match="wall-clock budget"):
        desc.simulate(np.arange(0.0, 500.0, 0.02), params=NO_AERO, max_wall_s=0.002)
    with pytest.raises(ac.SimulationError, match=r"at t = .* step budget of 100 steps"):
        desc.simulate(np.arange(0.0, 50.0, 0.02), params=NO_AERO, max_steps=100)

    held = held_alex()
    calls = []

    def breaks_later(q):   # fine at the initial state, fails once integration runs
        calls.append(1)
        if len(calls) > 20:
            raise RuntimeError("user g failed")
        return q[:1] - ac.neutral(held.model)[:1]
    row = np.zeros((1, held.model.nv))
    row[0, 0] = 1.0                     # the capsule's x translation
    held.system.add_user_constraint("breaks_later", 1, breaks_later, lambda q: row)
    with pytest.raises((ac.SimulationError, RuntimeError), match="user g failed"):
        held.simulate([0.0, 0.1])


def test_rigid_switch_locks_relative_motion():
    desc = ac.alex_system()
    rigid = desc.rigid()
    assert rigid.model.nv == 6 and rigid.n_constraint_rows == 0
    t = np.arange(0.0, 5.0 + 1e-9, 0.05)
    r = desc.simulate(t, system=rigid, q0=ac.neutral(rigid.model), params=NO_AERO)
    assert np.allclose(r.q[:, 2], 0.5 * 9.81 * t**2, rtol=1e-6, atol=1e-6)   # one rigid body in free fall
    assert abs(rigid.model.total_mass - desc.model.total_mass) < 1e-12


def test_suspended_equilibrium_and_modes():
    desc = ac.alex_system()
    held, st = suspended_equilibrium(desc, NO_AERO)
    assert st.residual < 1e-8
    # At rest: simulating from it does not move.
    r = held.simulate([0.0, 5.0], q0=st.q, params=NO_AERO)
    assert np.abs(r.v[-1]).max() < 1e-6
    ms = modes(held, st.q, params=NO_AERO)
    assert len(ms) == desc.model.nv - desc.system.n_constraint_rows - 6   # 6 dof welded away
    labels = [m["label"] for m in ms]
    assert labels[0] == "relative yaw (twist)" and 0.2 < ms[0]["freq_hz"] < 0.4   # paper: ~0.3 Hz
    assert "lateral" in labels and "longitudinal" in labels
    assert all(m["damping"] > 0 for m in ms)


def test_linear_twist_frequency_matches_the_nonlinear_simulation():
    """Independent check of the linearisation: the free response of the DAE
    oscillates at the linear twist frequency."""
    desc = ac.alex_system()
    held, st = suspended_equilibrium(desc, NO_AERO)
    twist_mode = modes(held, st.q, params=NO_AERO)[0]
    m = held.model
    dv = np.zeros(m.nv)
    dv[m.body(m.body_index("lines_l"))["idx_v"] + 2] = 0.02
    q0 = ac._core.consistent_state(held.system, held.parameter_vector(), inputs_zero(held.system), 0.0,
                                   ac.integrate(m, st.q, dv), np.zeros(m.nv)).q
    t = np.arange(0.0, 60.0, 0.02)
    r = held.simulate(t, q0=q0, params=NO_AERO)
    tw = np.array([twist(held, q) for q in r.q])
    tw -= tw.mean()
    zero_up = np.where((tw[:-1] < 0) & (tw[1:] >= 0))[0]
    f_sim = (len(zero_up) - 1) / (t[zero_up[-1]] - t[zero_up[0]])
    assert abs(f_sim - twist_mode["freq_hz"]) < 0.03 * twist_mode["freq_hz"]


def test_modes_command_writes_json(tmp_path):
    import json
    from alexcore.cli import main
    out = tmp_path / "modes.json"
    assert main(["modes", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert all({"freq_hz", "damping", "label"} <= set(d) for d in data)


def test_both_iteration_matrices_fly_the_same_flight():
    """The analytic iteration matrix and the difference quotients of the whole residual
    integrate card A's first 20 s to within the integrator's own error of each
    other (rtol 1e-6 moves the step sequence, so not bit for bit), and the analytic
    one spends no residuals on its matrices."""
    from alexcore.mechanics.flight import Flight
    from alexcore.records.synthetic import _flight_plan
    from alexcore.records.sensors import record_meta_template
    t, dl, dr, _, heading, _, _ = _flight_plan("A", None, None, record_meta_template())
    keep = t <= 20.0
    flight = Flight.build()
    trim = flight.trim(float(dl[0]), float(dr[0]), heading=heading)
    runs = {m: flight.simulate(t[keep], dl[keep], dr[keep], x0=trim, iteration_matrix=m)
            for m in ("analytic", "differences")}
    for field, tol in (("q", 1e-4), ("v", 2e-3)):
        a, b = getattr(runs["analytic"], field), getattr(runs["differences"], field)
        assert np.max(np.abs(a - b) / np.maximum(np.abs(b).max(axis=0), 1e-3)) < tol
    a, b = runs["analytic"].stats, runs["differences"].stats
    # Per step the difference run adds ~41 residuals per matrix; the analytic run none.
    assert b.residual_evals - a.residual_evals > 30 * b.jacobian_evals
    with pytest.raises(ValueError, match="iteration_matrix must be 'analytic' or 'differences'"):
        flight.simulate(t[keep], dl[keep], dr[keep], x0=trim, iteration_matrix="exact")
