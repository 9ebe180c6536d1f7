"""The flying ALEX: trim, relative motion, effects as branches of the model."""
import numpy as np
import pandas as pd
import pytest

import alexcore as ac
from alexcore.mechanics.flight import Flight
from alexcore.mechanics.modes import relative_motion_measures, trim_modes


@pytest.fixture(scope="module")
def nominal():
    return Flight.build()


@pytest.fixture(scope="module")
def card_a():
    from conftest import SHARED
    return pd.read_csv(SHARED / "flight-data/dev/dev_nominal_train.csv")


def relative_motion(flight, traj):
    m = np.array([relative_motion_measures(flight.description, q) for q in traj.q])
    return m[:, 0] - 0.112, m[:, 1], m[:, 5]   # xm, ym, psi_rel


def test_trim_matches_table1_and_the_sheet(nominal):
    tr = nominal.trim()
    # Table 1: flight velocity 10 m/s, sink 5 m/s, L/D < 2 (+ rounding); the sheet: 10.7, 9.6, 4.8, 2.0, 11 deg.
    assert abs(tr.airspeed - 10.0) < 1.0 and abs(tr.sink_rate - 5.0) < 0.5
    assert abs(tr.airspeed - 10.7) < 0.1 and abs(tr.horizontal_speed - 9.6) < 0.1 and abs(tr.sink_rate - 4.8) < 0.1
    assert abs(tr.glide_ratio - 2.0) < 0.05 and abs(np.degrees(tr.alpha) - 11.0) < 0.5
    assert abs(tr.relative_position[0] - 0.112) < 0.005   # the sheet's trim p_rel,x


def test_air_data_in_a_wind_is_relative_to_the_air(nominal):
    """The core's air data is what the trim report reads; the same state in a 3 m/s wind from the
    south has the wind blowing north and an air velocity 3 m/s off; a system without a parafoil
    has no air data, said so."""
    windy = Flight.build(params={"steady_wind.north_ms": 0.0, "steady_wind.east_ms": 0.0})
    tr = windy.trim()
    p = windy.parameter_vector({"steady_wind.speed_ms": 3.0, "steady_wind.from_deg": 180.0})   # blowing north
    inputs = windy.input_table([0.0, 1.0], [0.0, 0.0], [0.0, 0.0])
    still = ac._core.air_data(windy.system, windy.parameter_vector(), inputs, 0.0, tr.q, tr.v)
    moved = ac._core.air_data(windy.system, p, inputs, 0.0, tr.q, tr.v)
    assert still["V"] == pytest.approx(tr.airspeed, rel=1e-12) and still["alpha"] == pytest.approx(tr.alpha, rel=1e-12)
    assert np.allclose(moved["wind"], [3.0, 0.0, 0.0])
    assert np.linalg.norm(moved["va"] - still["va"]) == pytest.approx(3.0, rel=1e-9)
    with pytest.raises(ac.ModelError, match="no parafoil"):
        ac._core.air_data(ac.System(ac.alex_model()), np.zeros(0), inputs, 0.0, tr.q, tr.v)


def test_trim_is_steady(nominal):
    tr = nominal.trim()
    t = np.arange(0.0, 10.0 + 1e-9, 0.1)
    traj = nominal.simulate(t, 0.0, 0.0, x0=tr)
    assert np.abs(traj.v - traj.v[0]).max() < 1e-4
    assert np.abs(traj.vdot).max() < 1e-3


def test_a_turn_after_a_long_trim_flies_as_with_a_step_cap():
    """Without a step cap the integrator takes long steps in the trim and
    stops on the input's kink (InputTable.kinks; tests/cpp/test_dae.cpp has
    the body at rest that steps over a pull without the stops): the same
    turn as with steps capped at 0.02 s, in fewer steps."""
    fl = Flight.build(params={"Cm0": 2 * Flight.build().parameters["Cm0"]})
    t = np.arange(0.0, 25.0 + 1e-9, 0.02)
    dl = np.where(t >= 20.0, 0.25, 0.0)
    trim = fl.trim()
    free = fl.simulate(t, dl, 0.0, x0=trim)
    capped = fl.simulate(t, dl, 0.0, x0=trim, max_step=0.02)
    r_free, r_capped = free.v[:, 5], capped.v[:, 5]   # the capsule's yaw rate
    assert np.abs(r_free[t < 20.0]).max() < 1e-6
    assert np.abs(r_capped[-1]) > 0.05
    np.testing.assert_allclose(r_free, r_capped, atol=1e-3 * np.abs(r_capped).max())
    assert free.stats.steps < capped.stats.steps


def test_relative_motion_in_the_papers_ranges(nominal, card_a):
    """Card A (turns, doublet, symmetric brake): relative motion within what the
    paper measured: twist < 20 deg, lateral < 0.5 m, longitudinal < 0.3 m in
    the turns and the doublet; the twist oscillates near 0.3 Hz. (The
    symmetric brake pitches the canopy back by up to 0.5 m, in the truth
    simulator's record as in ours: more than the paper reports.)"""
    t = card_a.t.values
    traj = nominal.simulate(t, card_a.delta_l.values, card_a.delta_r.values)
    xm, ym, psi = relative_motion(nominal, traj)
    turns = (t >= 10.0) & (t <= 57.0)
    assert 2.0 < np.degrees(np.abs(psi).max()) < 20.0
    assert np.abs(ym).max() < 0.5 and np.abs(xm[turns]).max() < 0.3
    assert np.abs(xm).max() < 1.1 * np.nanmax(np.abs(card_a.xm.values))
    seg = (t >= 95.0) & (t <= 120.0)   # small left turn and trim: the free twist oscillation
    f = np.fft.rfftfreq(seg.sum(), 0.02)
    spec = np.abs(np.fft.rfft(psi[seg] - psi[seg].mean()))
    band = f > 0.1   # above the slow turn response itself
    f_peak = f[band][np.argmax(spec[band])]
    assert 0.2 < f_peak < 0.4


def test_modes_about_trim_match_the_paper(nominal):
    ms = [m for m in trim_modes(nominal) if m["freq_hz"] > 0]
    by_label = {}
    for m in ms:
        by_label.setdefault(m["label"], []).append(m["freq_hz"])
    assert any(0.2 < f < 0.4 for f in by_label["relative yaw (twist)"])       # paper ~0.3 Hz
    assert any(0.8 < f < 1.4 for f in by_label["longitudinal"])               # paper ~1.1 Hz
    assert any(0.5 < f < 1.5 for f in by_label["lateral"])                    # paper 0.5-1.5 Hz
    assert all(m["damping"] > 0 for m in ms)


def test_simulation_follows_the_independent_truth_simulator(nominal, card_a):
    """First sim-to-real comparison against a simulator we did not write:
    yaw rate and twist along dev_nominal_train's inputs, normalised RMS."""
    t = card_a.t.values
    traj = nominal.simulate(t, card_a.delta_l.values, card_a.delta_r.values,
                            x0=nominal.trim(heading=float(np.nanmean(card_a.psi.values[:5]))))
    _, _, psi = relative_motion(nominal, traj)
    ok = ~np.isnan(card_a.psi_rel.values)
    nrms_psi = np.sqrt(np.mean((psi[ok] - card_a.psi_rel.values[ok]) ** 2)) / np.std(card_a.psi_rel.values[ok])
    nrms_r = np.sqrt(np.mean((traj.v[:, 5] - card_a.r.values) ** 2)) / np.std(card_a.r.values)
    assert nrms_psi < 0.15 and nrms_r < 0.1   # measured 0.08 and 0.04 (sensor noise alone: ~0.07, 0.04)


@pytest.mark.filterwarnings("ignore::alexcore.mechanics.effects.EffectRangeWarning")   # zero: outside on purpose
@pytest.mark.parametrize("effect", [
    {"name": "steady_wind", "params": {"speed_ms": 0.0}},
    {"name": "relative_motion_drag", "params": {"cd_psi2": 0.0}},
    {"name": "apparent_mass", "params": {"scale": 0.0}},
])
def test_an_effect_at_zero_magnitude_is_the_nominal_model(nominal, effect):
    t = np.arange(0.0, 20.0 + 1e-9, 0.02)
    dl = np.where((t > 5) & (t < 10), 0.2, 0.0)
    ref = nominal.simulate(t, dl, 0.0)
    out = Flight.build(effects=[effect]).simulate(t, dl, 0.0)
    # Extra filter states (apparent mass) change IDA's step sequence: equal to the integration tolerance.
    assert np.abs(out.q - ref.q).max() < 1e-4


TURN_T = np.arange(0.0, 30.0 + 1e-9, 0.02)
TURN_DL = np.where((TURN_T > 5) & (TURN_T < 15), 0.25, 0.0)   # a 10 s left turn after 5 s of trim
LAG = {"name": "actuator_lag", "params": {"tau_s": 0.3, "delay_s": 0.1}}
FRICTION = {"name": "control_line_friction", "params": {"friction_n": 25.0}}


def _t_half(t, rate):
    """When the rate first passes half its peak."""
    return t[np.argmax(np.abs(rate) > 0.5 * np.abs(rate).max())]


@pytest.fixture(scope="module")
def turn_response(nominal):
    t, dl = TURN_T, TURN_DL
    runs = {"nominal": nominal.simulate(t, dl, 0.0)}
    for e in [LAG,
              {"name": "steady_wind", "params": {"speed_ms": 4.0, "from_deg": 270.0}},
              FRICTION,
              {"name": "line_elasticity", "params": {"k_n_per_m": 8000.0, "c_ns_per_m": 150.0}},
              {"name": "relative_motion_drag", "params": {"cd_psi2": 2.0}},
              {"name": "apparent_mass", "params": {"scale": 1.0}}]:
        runs[e["name"]] = Flight.build(effects=[e]).simulate(t, dl, 0.0)
    return t, runs


def test_actuator_lag_delays_the_turn(turn_response):
    t, runs = turn_response
    r0, r1 = runs["nominal"].v[:, 5], runs["actuator_lag"].v[:, 5]
    assert 0.2 < _t_half(t, r1) - _t_half(t, r0) < 0.8        # dead time 0.1 s + lag 0.3 s


def test_steady_wind_moves_the_ground_track_not_the_airspeed(turn_response):
    t, runs = turn_response
    nom, wind = runs["nominal"], runs["steady_wind"]
    assert abs((wind.q[-1, 1] - nom.q[-1, 1]) - 4.0 * t[-1]) < 2.0       # drifts east at 4 m/s
    assert np.abs(wind.v[:, :3] - nom.v[:, :3]).max() > 0.5               # body velocity w.r.t. ground changes
    # relative motion (an air-relative phenomenon) is unchanged in steady wind before the turn
    assert np.abs(wind.q[:200, 7:] - nom.q[:200, 7:]).max() < 1e-3


def test_control_line_friction_softens_small_inputs(turn_response):
    t, runs = turn_response
    assert np.abs(runs["control_line_friction"].v[:, 5]).max() < np.abs(runs["nominal"].v[:, 5]).max()


def test_line_elasticity_and_drag_and_apparent_mass_change_the_dynamics(turn_response):
    t, runs = turn_response
    for name in ("line_elasticity", "relative_motion_drag", "apparent_mass"):
        diff = np.abs(runs[name].v[:, 5] - runs["nominal"].v[:, 5]).max()
        assert diff > 1e-4, name
    # Relative-motion drag dissipates energy: more sink, so a larger z (down) 15 s after the turn.
    # Measured +0.42 m at cd_psi2 = 2 (+0.11 m at 0.5, +0.76 m at 4).
    assert runs["relative_motion_drag"].q[-1, 2] > runs["nominal"].q[-1, 2] + 0.2


def test_the_rigid_switch_keeps_the_actuator_stage():
    """Locking the relative motion freezes the joints, not the strokes' lag and play
    (lock_relative_motion dropped the actuator stage: both effects had no effect on a rigid build)."""
    rate = lambda effects: Flight.build(effects=effects, rigid=True).simulate(TURN_T, TURN_DL, 0.0).v[:, 5]
    r0, lagged, rubbing = rate([]), rate([LAG]), rate([FRICTION])
    assert 0.2 < _t_half(TURN_T, lagged) - _t_half(TURN_T, r0) < 0.8
    assert np.abs(rubbing).max() < np.abs(r0).max() - 1e-3


def test_unknown_effect_and_parameter_are_named():
    with pytest.raises(ValueError, match="unknown effect 'gravity_waves'"):
        Flight.build(effects=[{"name": "gravity_waves"}])
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) 'tau'"):
        Flight.build(effects=[{"name": "actuator_lag", "params": {"tau": 0.3}}])
    with pytest.raises(ValueError, match="unknown parameter 'Cxyz'"):
        Flight.build(params={"Cxyz": 1.0})


def test_every_sensor_channel_matches_the_truth_simulator_to_the_noise(tmp_path):
    """alexcore simulate --inputs dev_nominal_train: every channel differs from
    the record by about sqrt(2) x its noise (both carry independent noise).
    Measured ratios rms / (sqrt(2) sigma): 0.95-1.07 for all 26 channels but
    xm, ym (0.74: the record's pose noise is below its stated 0.02 m)."""
    from conftest import SHARED
    from alexcore.cli import main
    out = tmp_path / "sim"
    assert main(["simulate", "--inputs", str(SHARED / "flight-data/dev/dev_nominal_train"), "--out", str(out)]) == 0
    sim, rec = ac.read_record(out), ac.read_record(SHARED / "flight-data/dev/dev_nominal_train")
    for c in ac.SENSOR_CHANNELS:
        x, y = sim.data[c].values, rec.data[c].values
        ok = ~np.isnan(x) & ~np.isnan(y)
        d = x[ok] - y[ok]
        if c in ("phi", "psi", "psi_rel"):
            d = np.angle(np.exp(1j * d))
        ratio = np.sqrt(np.mean(d**2)) / (np.sqrt(2) * rec.noise_std[c])
        assert ratio < 1.25, (c, ratio)


def test_python_force_law_hook_reproduces_the_capsule_drag():
    """The user force hook (slow path): capsule drag written in Python instead
    of the built-in gives the same flight."""
    t = np.arange(0.0, 10.0 + 1e-9, 0.05)
    dl = np.where(t > 2.0, 0.2, 0.0)
    ref = Flight.build()
    r_ref = ref.simulate(t, dl, 0.0)
    f = Flight.build(params={"sw_capsule_drag": 0.0})
    m, p = f.system.model, f.parameters
    d = m.create_data()

    def capsule_drag(t, q, v, u, params):
        ac.forward_kinematics(m, d, q, v)
        R, _ = d.oMi[0]
        v_air = R @ v[:3]                                 # no wind here
        F_world = -0.5 * p["rho"] * p["CdS_load"] * np.linalg.norm(v_air) * v_air
        body = np.zeros((m.nbodies, 6))
        body[0, :3] = R.T @ F_world                         # at the capsule CG, the body origin
        return body, np.zeros(m.nv)

    f.system.add_user_force("python_capsule_drag", capsule_drag)
    r = f.simulate(t, dl, 0.0, x0=ref.trim())
    assert np.abs(r.q - r_ref.q).max() < 1e-5


@pytest.mark.parametrize("effects", [[], ["actuator_lag", "control_line_friction", "apparent_mass", "steady_wind"]])
def test_a_system_survives_text_and_pickle_bit_for_bit(effects):
    import pickle
    flight = Flight.build(effects=[{"name": e, "params": {}} for e in effects])
    text = ac.serialize_system(flight.system)
    t = np.arange(0.0, 4.0, 0.02)
    dl, dr = np.zeros_like(t), np.where(t > 1.0, 0.1, 0.0)
    x0 = flight.trim()
    ref = flight.simulate(t, dl, dr, x0=x0)
    for copy_ in (ac.deserialize_system(text), pickle.loads(pickle.dumps(flight.system))):
        assert ac.serialize_system(copy_) == text
        flight.system = copy_
        np.testing.assert_array_equal(flight.simulate(t, dl, dr, x0=x0).q, ref.q)


def test_malformed_system_text_names_the_line_and_element():
    text = ac.serialize_system(Flight.build().system)
    lines = text.splitlines()
    k = next(i for i, s in enumerate(lines) if s.startswith("force control_line"))
    bad = lines[:k + 1] + ["  points 0 0 0 0 99 0 0 0"] + lines[k + 2:]
    with pytest.raises(ac.ModelError, match=rf"line {k + 2} \(force element '.*'\).*not an integer in \[-1"):
        ac.deserialize_system("\n".join(bad) + "\n")
    with pytest.raises(ac.ModelError, match="line 1"):
        ac.deserialize_system("alexcore-system 2\n" + text.split("\n", 1)[1])
    with pytest.raises(ac.ModelError, match="unexpected end of text"):
        ac.deserialize_system(text[: text.index("forces")])
    system = ac.alex_system().system
    system.add_user_force("my_push", lambda *a: None)
    with pytest.raises(ac.ModelError, match="'my_push'.*Python callable"):
        ac.serialize_system(system)


def test_idas_sensitivities_match_central_differences(nominal):
    """Forward sensitivities of a turn entry against central differences of
    tightly integrated runs (the root's velocity and rates, which the sensor
    channels see); x0 held fixed, so only the dynamics' dependence is tested."""
    fl = nominal
    t = np.arange(0.0, 3.0, 0.02)
    dl = np.where(t > 0.5, 0.1, 0.0)
    x0 = fl.trim(0.0, 0.0)
    p = fl.parameter_vector()
    names = list(fl.system.parameter_names)
    inputs = fl.input_table(t, dl, 0.0 * t)

    def run(pv, sens=(), rtol=1e-6):
        opt = ac._core.SimulationOptions()
        opt.rtol = rtol
        return ac._core.simulate_dae(fl.system, pv, inputs, x0.q, x0.v, t, opt, sensitivity_parameters=list(sens))

    params = ["CYb", "Cnda", "k_ctrl"]
    got = run(p, [names.index(n) for n in params]).sensitivities
    for k, name in enumerate(params):
        i = names.index(name)
        h = 1e-2 * abs(p[i])
        pp, pm = p.copy(), p.copy()
        pp[i] += h
        pm[i] -= h
        fd = (run(pp, rtol=1e-10).v[:, :6] - run(pm, rtol=1e-10).v[:, :6]) / (2 * h)
        err = np.abs(got[k].v[:, :6] - fd).max() / np.abs(fd).max()
        assert np.abs(fd).max() > 0 and err < 0.02, (name, err)
    with pytest.raises(ac.ModelError, match="sensitivity parameter index"):
        run(p, [len(names)])
