"""The sensor model (C++ measure, Python noise/rates/dropouts) and Dryden turbulence."""
import json

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import trapezoid
from scipy.spatial.transform import Rotation

import alexcore as ac
import reference_sensors as reference
from alexcore.mechanics.effects import Effect

G = 9.81


@pytest.fixture(scope="module")
def desc():
    return ac.alex_model_description()


@pytest.fixture
def meta():
    return ac.record_meta_template()


def capsule_state(model, euler=(0.0, 0.0, 0.0), position=(0.0, 0.0, 0.0), v_body=(0, 0, 0), omega=(0, 0, 0)):
    """Capsule pose and velocity (capsule axes), the rest of the tree at design and at rest."""
    q = ac.neutral(model)
    q[0:3] = position
    q[3:7] = Rotation.from_euler("ZYX", euler[::-1]).as_quat()   # Rz(psi) Ry(theta) Rx(phi), [x y z w]
    v = np.zeros(model.nv)
    v[0:3], v[3:6] = v_body, omega
    return q, v, np.zeros(model.nv)


def random_states(model, rng, n, spread=0.15):
    """States around the design configuration: joint angles, rates and accelerations of a flight."""
    Q, V, A = [], [], []
    for _ in range(n):
        dq = spread * rng.standard_normal(model.nv)
        dq[0:3] = rng.normal(0.0, 50.0, 3)
        dq[3:6] = rng.uniform(-0.6, 0.6, 3)
        Q.append(ac.integrate(model, ac.neutral(model), dq))
        V.append(rng.normal(0.0, 1.0, model.nv) + np.r_[10.0, 0, 5.0, np.zeros(model.nv - 3)])
        A.append(rng.normal(0.0, 2.0, model.nv))
    return np.array(Q), np.array(V), np.array(A)


def measure_one(desc, cfg, q, v, a):
    y = ac.measure(desc.model, desc.model.create_data(), cfg, q, v, a)
    return dict(zip(ac.SENSOR_CHANNELS, y))


# --- inertial sensors, attitude, GPS ------------------------------------------------------------

def test_level_unaccelerated_capsule_reads_minus_g(desc, meta):
    cfg = ac.sensor_config(desc, meta)
    y = measure_one(desc, cfg, *capsule_state(desc.model, v_body=(10.7, 0.0, 4.8)))
    assert [y["ax"], y["ay"], y["az"]] == pytest.approx([0.0, 0.0, -G], abs=1e-12)
    assert [y["p"], y["q"], y["r"]] == pytest.approx([0, 0, 0], abs=1e-15)


@pytest.mark.parametrize("phi,theta", [(0.3, 0.0), (0.0, -0.4), (0.25, 0.35)])
def test_tilted_capsule_reads_gravity_components(desc, meta, phi, theta):
    cfg = ac.sensor_config(desc, meta)
    y = measure_one(desc, cfg, *capsule_state(desc.model, euler=(phi, theta, 1.0)))
    expect = [G * np.sin(theta), -G * np.sin(phi) * np.cos(theta), -G * np.cos(phi) * np.cos(theta)]
    assert [y["ax"], y["ay"], y["az"]] == pytest.approx(expect, abs=1e-12)
    assert [y["phi"], y["theta"], y["psi"]] == pytest.approx([phi, theta, 1.0], abs=1e-12)


def test_rotating_capsule_reads_its_rates_and_a_turn_its_centripetal_force(desc, meta):
    cfg = ac.sensor_config(desc, meta)
    rates = (0.1, -0.2, 0.3)
    y = measure_one(desc, cfg, *capsule_state(desc.model, omega=rates))
    assert [y["p"], y["q"], y["r"]] == pytest.approx(rates, abs=1e-15)
    # A level turn at speed U and yaw rate r: body velocity constant, a = omega x v = (0, U r, 0).
    U, r = 10.0, 0.3
    y = measure_one(desc, cfg, *capsule_state(desc.model, v_body=(U, 0, 0), omega=(0, 0, r)))
    assert [y["ax"], y["ay"], y["az"]] == pytest.approx([0.0, U * r, -G], abs=1e-12)


def test_euler_angles_round_trip(desc, meta, rng):
    cfg = ac.sensor_config(desc, meta)
    for _ in range(50):
        e = (rng.uniform(-np.pi, np.pi), rng.uniform(-1.5, 1.5), rng.uniform(-np.pi, np.pi))
        y = measure_one(desc, cfg, *capsule_state(desc.model, euler=e))
        assert [y["phi"], y["theta"], y["psi"]] == pytest.approx(e, abs=1e-9)


def test_gps_from_origin_and_ground_velocity_ned(desc, meta):
    origin = (100.0, -50.0, -900.0)
    cfg = ac.sensor_config(desc, meta, gps_origin=origin)
    euler, v_body = (0.1, -0.05, 2.0), np.array([10.0, 0.5, 4.0])
    q, v, a = capsule_state(desc.model, euler=euler, position=(300.0, 20.0, -750.0), v_body=v_body)
    y = measure_one(desc, cfg, q, v, a)
    assert [y["x_n"], y["y_e"], y["z_d"]] == pytest.approx([200.0, 70.0, 150.0], abs=1e-12)
    R = Rotation.from_euler("ZYX", euler[::-1]).as_matrix()
    assert [y["vn"], y["ve"], y["vd"]] == pytest.approx(R @ v_body, abs=1e-12)


def test_simulated_motion_is_consistent_with_the_derivatives_of_the_channels(meta):
    """On a DAE simulation of the ALEX rig (gravity, no aerodynamics): the accelerometer is
    d/dt of the GPS velocity (R f + g), the velocity d/dt of the position, the gyro R^T dR/dt."""
    sd = ac.alex_system()
    v0 = np.zeros(sd.model.nv)
    v0[0:3], v0[3:6] = (10.0, 0.0, 5.0), (0.2, -0.1, 0.3)
    t = np.linspace(0.0, 1.0, 1001)
    res = sd.simulate(t, v0=v0, rtol=1e-8, params=sd.parameter_sets["mechanism"])  # the mechanism alone: no drag
    c = dict(zip(ac.SENSOR_CHANNELS, ac.measure_trajectory(sd, res.q, res.v, res.vdot, meta).T))
    ddt = lambda x: (x[2:] - x[:-2]) / (2 * (t[1] - t[0]))
    pos, vel = (np.c_[c[a], c[b], c[d]] for a, b, d in [("x_n", "y_e", "z_d"), ("vn", "ve", "vd")])
    R = Rotation.from_euler("ZYX", np.c_[c["psi"], c["theta"], c["phi"]]).as_matrix()
    acc = np.einsum("nij,nj->ni", R, np.c_[c["ax"], c["ay"], c["az"]]) + np.asarray(sd.model.gravity)
    # Falling, the capsule feels only the rig's pull (about 0.2 m/s^2): f must hold to far better.
    assert 0.05 < np.abs(np.c_[c["ax"], c["ay"], c["az"]]).max() < 1.0
    assert np.abs(ddt(vel) - acc[1:-1]).max() < 1e-3
    assert np.abs(ddt(pos) - vel[1:-1]).max() < 1e-5
    W = np.einsum("nji,njk->nik", R[1:-1], ddt(R))
    assert np.abs(np.c_[W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]] - np.c_[c["p"], c["q"], c["r"]][1:-1]).max() < 5e-5


def test_imu_bias_adds_to_gyro_and_accelerometer(desc, meta, rng):
    Q, V, A = random_states(desc.model, rng, 5)
    clean = ac.measure_trajectory(desc, Q, V, A, meta)
    biased = ac.measure_trajectory(desc, Q, V, A, meta, effects=[{"name": "imu_bias", "params": {"gyro_z": -0.02}}])
    d = Effect("imu_bias").params
    expect = np.r_[d["gyro_x"], d["gyro_y"], -0.02, d["accel_x"], d["accel_y"], d["accel_z"]]
    assert np.allclose(biased[:, :6] - clean[:, :6], expect, atol=1e-12)
    assert np.array_equal(biased[:, 6:], clean[:, 6:], equal_nan=True)


def test_quaternions_off_by_the_integrators_tolerance_are_measured_as_unit_ones(desc, meta, rng):
    Q, V, A = random_states(desc.model, rng, 3)
    clean = ac.measure_trajectory(desc, Q, V, A, meta)
    off = Q.copy()
    off[:, 3:7] *= 1.0 + 2e-6   # a fit's trial step left the capsule quaternion this far off
    assert np.allclose(ac.measure_trajectory(desc, off, V, A, meta), clean, atol=1e-9, equal_nan=True)
    off[1, 3:7] *= 1.01
    with pytest.raises(ac.ModelError, match="sample 1.*quaternion.*norm"):
        ac.measure_trajectory(desc, off, V, A, meta)


# --- camera and relative motion ------------------------------------------------------------------

def test_design_pixels_near_the_trim_pixels_of_the_sheet(desc, meta):
    cfg = ac.sensor_config(desc, meta)
    y = measure_one(desc, cfg, *capsule_state(desc.model))
    uv = np.array([[y[f"u{i}"], y[f"v{i}"]] for i in range(1, 5)])
    trim = np.array([[210, 315], [430, 315], [220, 178], [420, 180]])
    assert np.abs(uv - trim).max() < 15.0
    # The design configuration: canopy CG straight above, rigging pitch only.
    assert [y["xm"], y["ym"], y["psi_rel"]] == pytest.approx([-0.112, 0.0, 0.0], abs=1e-12)


def test_cpp_camera_and_pose_agree_with_the_opencv_camera_model(desc, meta, rng):
    """Pixels (1e-9 px) and the derived pose (1e-9) against alexcore.reconstruction.camera (OpenCV PnP)."""
    Q, V, A = random_states(desc.model, rng, 40, spread=0.08)
    for effects in ([], ["camera_misalignment"], ["lens_distortion"], ["imu_bias", "camera_misalignment"]):
        cfg = ac.sensor_config(desc, meta, effects, gps_origin=(1.0, 2.0, 3.0))
        ours = ac.measure_trajectory(desc, Q, V, A, meta, effects, gps_origin=(1.0, 2.0, 3.0))
        ref = reference.measure_trajectory(desc.model, cfg, Q, V, A)
        assert np.abs(ours[:, :15] - ref[:, :15]).max() < 1e-9, effects
        # Video only where all four markers lie in the image.
        u, v = ref[:, 18::2], ref[:, 19::2]
        seen = np.all((u >= 0) & (u <= 640) & (v >= 0) & (v <= 480), axis=1)
        assert seen.sum() >= 30 and np.array_equal(np.isfinite(ours[:, 15:]).all(axis=1), seen), effects
        assert np.all(np.isnan(ours[~seen, 15:]))
        assert np.abs(ours[seen, 18:] - ref[seen, 18:]).max() < 1e-9, effects
        # With a camera-model error the pixels fit no pose exactly; OpenCV's LM stops early
        # there (test below), so the two least-squares poses agree to 1e-4 only.
        tol = 1e-4 if "lens_distortion" in effects else 1e-9
        assert np.abs(ours[seen, 15:18] - ref[seen, 15:18]).max() < tol, effects


def test_pose_fit_under_lens_distortion_ends_at_least_as_low_as_opencv(desc, meta, rng):
    Q, V, A = random_states(desc.model, rng, 20, spread=0.06)
    cfg = ac.sensor_config(desc, meta, ["lens_distortion"])
    cal, true = reference.python_camera(cfg.camera), reference.python_camera(cfg.camera_true)
    m = np.array(cfg.markers)
    data = desc.model.create_data()
    for q in Q:
        ac.forward_kinematics(desc.model, data, q)
        (Rc, tc), (Rn, _) = data.oMi[cfg.capsule], data.oMi[cfg.canopy]
        R, p = Rc.T @ Rn, Rc.T @ (ac.point_position(data, cfg.canopy, cfg.canopy_cg) - tc)
        uv = true.project(p + m @ R.T)
        ours = ac._core.canopy_pose_from_pixels(cfg.camera, m, uv, R, p)
        cv = cal.canopy_pose_from_pixels(uv, m)
        rms = lambda R, p: np.sqrt(np.mean((cal.project(p + m @ R.T) - uv) ** 2))
        assert ours["converged"] and ours["reprojection_px"] == pytest.approx(rms(ours["R_rel"], ours["p_rel"]), abs=1e-12)
        # OpenCV reports the RMS over the 4 points of the 2-D distance: sqrt(2) times ours (8 coordinates).
        assert 0.01 < ours["reprojection_px"] <= cv.reprojection_px / np.sqrt(2) + 1e-12


def test_pose_from_pixels_is_the_true_pose_when_the_cameras_agree(desc, meta, rng):
    cfg = ac.sensor_config(desc, meta)
    cam, markers = cfg.camera, np.array(cfg.markers)
    for _ in range(20):
        R = Rotation.from_euler("xyz", rng.normal(0, 0.15, 3)).as_matrix() @ Rotation.from_euler("y", -12, degrees=True).as_matrix()
        p = np.array([0.0, 0.0, -5.35]) + rng.normal(0, 0.3, 3)
        uv = ac._core.camera_project(cam, p + markers @ R.T)
        start_R = R @ Rotation.from_rotvec(rng.normal(0, 0.05, 3)).as_matrix()
        fix = ac._core.canopy_pose_from_pixels(cam, markers, uv, start_R, p + rng.normal(0, 0.1, 3))
        assert fix["converged"] and fix["iterations"] < 10
        assert np.abs(fix["R_rel"] - R).max() < 1e-9 and np.abs(fix["p_rel"] - p).max() < 1e-9
        assert fix["reprojection_px"] < 1e-9


def test_yaw_misalignment_shifts_psi_rel_by_its_angle(desc, meta):
    q, v, a = capsule_state(desc.model)
    base = measure_one(desc, ac.sensor_config(desc, meta), q, v, a)
    for dyaw in (2.0, -3.0):
        cfg = ac.sensor_config(desc, meta, [{"name": "camera_misalignment",
                                             "params": {"droll_deg": 0.0, "dpitch_deg": 0.0, "dyaw_deg": dyaw}}])
        y = measure_one(desc, cfg, q, v, a)
        # Camera z points up (-z capsule): a camera turned by dyaw sees the canopy turned by +dyaw about capsule z.
        assert np.degrees(y["psi_rel"] - base["psi_rel"]) == pytest.approx(dyaw, abs=0.01)
        assert abs(y["xm"] - base["xm"]) < 1e-6 and abs(y["ym"] - base["ym"]) < 1e-6


def test_misalignment_bias_matches_the_dev_records(desc, meta, shared):
    """At trim the truth simulator's misaligned camera shifts the channels as ours does: the
    difference of the first 10 s (trim) of the misaligned and nominal training records."""
    dev = shared / "flight-data" / "dev"
    trim = {n: ac.read_record(dev / f"dev_{n}_train").data.iloc[:500].mean()
            for n in ("nominal", "camera_misalignment")}
    truth = json.loads((dev / "dev_camera_misalignment_train.truth.json").read_text())
    q, v, a = capsule_state(desc.model)
    base = measure_one(desc, ac.sensor_config(desc, meta), q, v, a)
    y = measure_one(desc, ac.sensor_config(desc, meta, truth["effects"]), q, v, a)
    for c, tol in [("xm", 0.02), ("ym", 0.02), ("psi_rel", 0.005), ("u1", 2.0), ("v1", 2.0), ("u3", 2.0), ("v3", 2.0)]:
        measured = trim["camera_misalignment"][c] - trim["nominal"][c]
        assert y[c] - base[c] == pytest.approx(measured, abs=tol), c


def test_marker_behind_the_camera_gives_no_video(desc, meta):
    cfg = ac.sensor_config(desc, meta)
    q, v, a = capsule_state(desc.model)
    q[desc.model.body(desc.model.body_index("harness_l"))["idx_q"]] = np.pi   # the rig folded below
    q[desc.model.body(desc.model.body_index("harness_r"))["idx_q"]] = np.pi
    y = ac.measure(desc.model, desc.model.create_data(), cfg, q, v, a)
    assert np.all(np.isnan(y[15:])) and np.all(np.isfinite(y[:15]))


def test_bad_inputs_raise_model_error(desc, meta, rng):
    Q, V, A = random_states(desc.model, rng, 3)
    with pytest.raises(ac.ModelError, match="N x nq"):
        ac.measure_trajectory(desc, Q[:, :-1], V, A, meta)
    Q[1, 3:7] *= 2.0
    with pytest.raises(ac.ModelError, match="sample 1"):
        ac.measure_trajectory(desc, Q, V, A, meta)
    with pytest.raises(ac.ModelError, match="unknown effect 'fog'"):
        ac.sensor_config(desc, meta, ["fog"])
    with pytest.raises(ac.ModelError, match="unknown parameter"):
        ac.sensor_config(desc, meta, [{"name": "imu_bias", "params": {"gyro": 0.1}}])
    cfg = ac.sensor_config(desc, meta, ["turbulence", {"name": "actuator_lag", "params": {"tau_s": 0.3}}])
    assert cfg.camera == cfg.camera_true
    bad = ac.record_meta_template()
    bad["camera"]["fx"] = -1.0
    with pytest.raises(ac.ModelError, match="fx"):
        ac.sensor_config(desc, bad)


# --- noise, rates, dropouts, records -------------------------------------------------------------

def hover_trajectory(model, n, rate=50.0):
    """n samples of one state (so the noise-free value is constant), at the row rate."""
    q, v, a = capsule_state(model, euler=(0.05, -0.03, 1.0), position=(10.0, 5.0, 150.0), v_body=(10.0, 0, 5.0))
    return np.arange(n) / rate, np.tile(q, (n, 1)), np.tile(v, (n, 1)), np.tile(a, (n, 1))


def test_noise_has_the_stated_std(desc, meta):
    t, Q, V, A = hover_trajectory(desc.model, 20000)
    clean = ac.measure_trajectory(desc, Q[:1], V[:1], A[:1], meta)[0]
    df = ac.sensor_table(desc, t, Q, V, A, meta, seed=3)
    for j, c in enumerate(ac.SENSOR_CHANNELS):
        e = df[c].to_numpy() - clean[j]
        e = e[np.isfinite(e)]
        assert e.size > 9000
        assert np.std(e) == pytest.approx(meta["noise_std"][c], rel=0.05), c
        assert abs(np.mean(e)) < 4 * meta["noise_std"][c] / np.sqrt(e.size), c


def test_rates_and_dropouts(desc, meta):
    t, Q, V, A = hover_trajectory(desc.model, 6001)
    counts = []
    for seed in range(12):
        df = ac.sensor_table(desc, t, Q, V, A, meta, seed=seed)
        video = [c for c, r in meta["channel_rate_hz"].items()]
        assert df[video].iloc[1::2].isna().all().all()             # 25 Hz: odd rows empty
        fast = [c for c in ac.SENSOR_CHANNELS if c not in video]
        assert df[fast].notna().all().all()
        missing = df["u1"].iloc[::2].isna().to_numpy()            # the video frames
        assert np.array_equal(df[video].iloc[::2].isna().to_numpy(), np.repeat(missing[:, None], len(video), 1))
        edges = np.diff(np.r_[0, missing.astype(int), 0])
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        lengths = (ends - starts) * 0.04                          # s, in whole frames
        assert 3 <= len(starts) <= 5
        assert lengths.min() >= 0.2 - 0.04 and lengths.max() <= 1.0 + 0.04
        assert len(df.attrs["video_dropouts"]) == len(starts)
        counts.append(len(starts))
    assert set(counts) == {3, 4, 5}
    a = ac.sensor_table(desc, t, Q, V, A, meta, seed=5)
    b = ac.sensor_table(desc, t, Q, V, A, meta, seed=5)
    assert a.equals(b) and not a.equals(ac.sensor_table(desc, t, Q, V, A, meta, seed=6))


def test_sensor_table_makes_a_valid_record(desc, meta, rng, tmp_path):
    n = 600
    Q, V, A = random_states(desc.model, rng, n, spread=0.05)
    Q[:, 3:7] = Rotation.from_euler("ZYX", np.c_[np.linspace(-3.1, 3.1, n), np.zeros(n), np.zeros(n)]).as_quat()
    t = np.arange(n) / 50.0
    df = ac.sensor_table(desc, t, Q, V, A, meta, effects=["lens_distortion", "imu_bias"], seed=1)
    assert list(df.columns) == ["t", *ac.SENSOR_CHANNELS]
    assert df[["phi", "psi", "psi_rel"]].abs().max().max() <= np.pi
    df.insert(1, "delta_l", 0.0)
    df.insert(2, "delta_r", 0.1)
    rec = ac.Record(df, {**meta, "flight": "sim", "maneuvers": [{"name": "all", "t_start": 0.0, "t_end": t[-1]}]})
    ac.write_record(rec, tmp_path / "sim")
    back = ac.read_record(tmp_path / "sim")
    assert back.data.equals(rec.data) and back.noise_std == meta["noise_std"]


# --- Dryden turbulence ---------------------------------------------------------------------------

FT = 0.3048


def dryden_expected(w20, h_m):
    h = min(max(h_m / FT, 10.0), 1000.0)
    f = 0.177 + 0.000823 * h
    sw = 0.1 * w20
    return np.array([sw / f**0.4, sw / f**0.4, sw]), np.array([h / f**1.2, h / f**1.2, h]) * FT


@pytest.mark.parametrize("h_m", [2.0, 50.0, 150.0, 304.8, 900.0])
def test_dryden_scales_follow_mil_f_8785c(h_m):
    s = ac.dryden_scales(7.7, h_m)
    sigma, length = dryden_expected(7.7, h_m)
    assert np.allclose(s["sigma"], sigma, rtol=1e-12) and np.allclose(s["length"], length, rtol=1e-12)
    if h_m >= 304.8:   # above 1000 ft: isotropic, L = 1000 ft
        assert np.allclose(s["length"], 304.8) and np.allclose(s["sigma"], 0.77)


def dryden_psd_hz(f, sigma, L, V, lateral):
    """One-sided PSD in (m/s)^2/Hz of the Dryden spectra (MIL-F-8785C), at f [Hz]."""
    T, w = L / V, 2 * np.pi * f
    if not lateral:
        phi = sigma**2 * 2 * T / np.pi / (1 + (T * w) ** 2)
    else:
        phi = sigma**2 * T / np.pi * (1 + 3 * (T * w) ** 2) / (1 + (T * w) ** 2) ** 2
    return 2 * np.pi * phi


def test_dryden_psd_and_its_figure(tmp_path):
    f = np.logspace(-4, 1, 50)
    for lateral in (False, True):
        assert np.allclose(ac.dryden_psd(f, 0.8, 300.0, 10.0, lateral), dryden_psd_hz(f, 0.8, 300.0, 10.0, lateral))
    # One-sided over f: the integral is sigma^2.
    for lateral in (False, True):
        x = np.logspace(-7, 3, 200001)
        assert trapezoid(dryden_psd_hz(x, 0.8, 300.0, 10.0, lateral), x) == pytest.approx(0.64, rel=2e-3)
    png = ac.plot_turbulence_spectra(tmp_path / "psd.png", duration=2.0e4)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_dryden_series_has_the_variance_and_the_spectrum():
    w20, h, V, dt = 15.0, 60.0, 10.0, 0.1
    g = ac.turbulence_series(w20, h, V, dt, 2.0e5, 11).to_numpy()[:, 1:]
    sigma, L = dryden_expected(w20, h)
    assert np.allclose(g.std(axis=0), sigma, rtol=0.05)
    assert np.all(np.abs(g.mean(axis=0)) < 0.05 * sigma)
    assert abs(np.corrcoef(g.T)[0, 1]) < 0.02 and abs(np.corrcoef(g.T)[1, 2]) < 0.02   # independent components
    for j in range(3):
        T = L[j] / V
        f, S = signal.welch(g[:, j], fs=1 / dt, nperseg=2**14)
        # Log-spaced bands from a tenth to ten times the corner frequency 1/(2 pi T).
        fc = 1 / (2 * np.pi * T)
        edges = fc * np.logspace(-1, 1, 9)
        for lo, hi in zip(edges[:-1], edges[1:]):
            band = (f >= lo) & (f < hi)
            ratio = S[band].mean() / dryden_psd_hz(f[band], sigma[j], L[j], V, j > 0).mean()
            assert ratio == pytest.approx(1.0, abs=0.15), (j, lo)


def test_dryden_series_is_reproducible_and_checks_inputs():
    a = ac.turbulence_series(7.7, 900.0, 10.7, 0.02, 120.0, 21)
    assert len(a) == 6001 and a["t"].iloc[-1] == pytest.approx(120.0)
    assert a.equals(ac.turbulence_series(7.7, 900.0, 10.7, 0.02, 120.0, 21))
    assert not a.equals(ac.turbulence_series(7.7, 900.0, 10.7, 0.02, 120.0, 22))
    assert np.all(ac.turbulence_series(0.0, 900.0, 10.7, 0.02, 10.0, 1)[["u", "v", "w"]].to_numpy() == 0.0)
    for bad in [dict(airspeed_ms=0.0), dict(dt=0.0), dict(duration=-1.0), dict(w20_ms=-1.0)]:
        args = dict(w20_ms=7.7, altitude_m=900.0, airspeed_ms=10.7, dt=0.02, duration=1.0, seed=1) | bad
        with pytest.raises(ac.ModelError):
            ac.turbulence_series(**args)
