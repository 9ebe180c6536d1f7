"""Checks of the multibody core on their own terms (finite differences,
conservation laws, the manifold, bad input) and against MuJoCo, on the ALEX
tree and random trees of every joint type."""
import copy
import pickle

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import alexcore as ac
from alexcore.mechanics.model import DATA_DIR, load_model
from trees import random_state, random_tree

import tomllib


def alex_raw():
    return tomllib.loads((DATA_DIR / "alex.toml").read_text())


def models(rng):
    yield "alex", ac.alex_model()
    for root in ("free", "revolute", "spherical"):
        yield f"random-{root}", random_tree(rng, n=9, root=root)


def poses(model, data, q):
    ac.forward_kinematics(model, data, q)
    return data.oMi


# --- Jacobians against finite differences along q (+) eps e_k -------------------

@pytest.mark.parametrize("k", range(4))
def test_jacobians_match_finite_differences(k):
    rng = np.random.default_rng(10 + k)
    name, model = list(models(rng))[k]
    data, dp, dm = model.create_data(), model.create_data(), model.create_data()
    q, _, _ = random_state(model, rng)
    eps = 1e-6
    oMi = poses(model, data, q)
    plus, minus = [], []
    for j in range(model.nv):
        e = np.zeros(model.nv)
        e[j] = eps
        plus.append(poses(model, dp, ac.integrate(model, q, e)))
        minus.append(poses(model, dm, ac.integrate(model, q, -e)))
    for body in range(model.nbodies):
        R0, p0 = oMi[body]
        point = rng.uniform(-1, 1, 3)
        J = {f: ac.body_jacobian(model, data, body, f) for f in ("local", "world", "local_world_aligned")}
        Jp = ac.point_jacobian(model, data, body, point)
        for j in range(model.nv):
            (Rp, pp), (Rm, pm) = plus[j][body], minus[j][body]
            d_origin = (pp - pm) / (2 * eps)
            d_point = (Rp @ point + pp - Rm @ point - pm) / (2 * eps)
            omega = (Rotation.from_matrix(Rp @ R0.T).as_rotvec()
                     - Rotation.from_matrix(Rm @ R0.T).as_rotvec()) / (2 * eps)   # world frame
            expected = {
                "local_world_aligned": np.r_[d_origin, omega],
                "local": np.r_[R0.T @ d_origin, R0.T @ omega],
                "world": np.r_[d_origin - np.cross(omega, p0), omega],   # spatial velocity at the world origin
            }
            where = f"{name}, body {body}, column {j}"
            assert np.allclose(Jp[:, j], d_point, atol=1e-6), where
            for f, col in expected.items():
                assert np.allclose(J[f][:, j], col, atol=1e-6), (where, f)


# --- the configuration manifold --------------------------------------------------

@pytest.mark.parametrize("k", range(4))
def test_integrate_difference_round_trip(k):
    rng = np.random.default_rng(20 + k)
    name, model = list(models(rng))[k]
    for _ in range(10):
        q0, _, _ = random_state(model, rng)
        q1, _, _ = random_state(model, rng)
        v = 0.5 * rng.standard_normal(model.nv)   # rotations below pi: log is exp's inverse
        assert np.allclose(ac.difference(model, q0, ac.integrate(model, q0, v)), v, atol=1e-10), name
        q1b = ac.integrate(model, q0, ac.difference(model, q0, q1))
        assert np.allclose(ac.difference(model, q1, q1b), 0, atol=1e-10), name
        assert np.allclose(ac.difference(model, q0, q0), 0, atol=1e-15), name


# --- a free-floating ALEX without gravity: energy and momentum -------------------

def rk4_step(model, data, q, v, dt):
    """Classical RK4 on (q, v), q_dot = tangent_map(q) v, stages projected onto unit quaternions."""
    tau = np.zeros(model.nv)

    def f(q, v):
        q = ac.normalize(model, q)
        return ac.tangent_map(model, q) @ v, ac.aba(model, data, q, v, tau)

    k1 = f(q, v)
    k2 = f(q + 0.5 * dt * k1[0], v + 0.5 * dt * k1[1])
    k3 = f(q + 0.5 * dt * k2[0], v + 0.5 * dt * k2[1])
    k4 = f(q + dt * k3[0], v + dt * k3[1])
    q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
    v = v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return ac.normalize(model, q), v


def free_floating_alex():
    raw = copy.deepcopy(alex_raw())
    raw["model"]["gravity"] = [0.0, 0.0, 0.0]
    return load_model(raw, source="alex.toml without gravity").model


def test_free_floating_alex_conserves_energy_and_momentum():
    model = free_floating_alex()
    data = model.create_data()
    rng = np.random.default_rng(5)
    q = ac.neutral(model)
    # Tumbling with every joint moving. The light rods whip up to ~5 rad/s from
    # this start; faster starts (0.3 instead of 0.1) reach ~50 rad/s, and RK4's
    # error at dt = 1e-3 grows as (omega dt)^4 to 1e-4.
    v = 0.1 * rng.standard_normal(model.nv)
    T0 = ac.kinetic_energy(model, data, q, v)
    h0 = ac.momentum(model, data, q, v)
    dt, steps = 1e-3, 20000                   # 20 s
    worst_T, worst_h = 0.0, 0.0
    for n in range(steps):
        q, v = rk4_step(model, data, q, v, dt)
        if n % 100 == 99:
            worst_T = max(worst_T, abs(ac.kinetic_energy(model, data, q, v) - T0) / T0)
            worst_h = max(worst_h, np.max(np.abs(ac.momentum(model, data, q, v) - h0)) / np.max(np.abs(h0)))
    assert np.max(np.abs(ac.difference(model, ac.neutral(model), q))) > 1.0   # it did move
    assert worst_T < 1e-7, worst_T   # measured 2.5e-9
    assert worst_h < 1e-7, worst_h   # [linear; angular] about the origin, measured 3.6e-9


def test_energy_error_is_the_integrators_fourth_order():
    """Halving dt divides the energy error by ~16: the dynamics conserve energy
    exactly and what is left is RK4's error (a wrong term in aba would not)."""
    model = free_floating_alex()
    data = model.create_data()
    q0 = ac.neutral(model)
    v0 = 0.5 * np.random.default_rng(5).standard_normal(model.nv)
    T0 = ac.kinetic_energy(model, data, q0, v0)
    errors = []
    for dt in (2e-3, 1e-3):
        q, v = q0, v0
        for _ in range(round(1.0 / dt)):
            q, v = rk4_step(model, data, q, v, dt)
        errors.append(abs(ac.kinetic_energy(model, data, q, v) - T0) / T0)
    assert 10 < errors[0] / errors[1] < 24, errors


# --- bad models and bad inputs ---------------------------------------------------

def body_entry(raw, name):
    return next(b for b in raw["body"] if b["name"] == name)


def spoil(change):
    raw = copy.deepcopy(alex_raw())
    change(raw)
    return raw


BAD_MODELS = {
    "negative mass": (lambda r: body_entry(r, "canopy").update(mass=-13.1), "canopy"),
    "zero mass": (lambda r: body_entry(r, "riser_l").update(mass=0.0), "riser_l"),
    "asymmetric inertia": (lambda r: body_entry(r, "capsule").update(
        inertia=[[4.17, 0.5, 0], [0, 15.1, 0], [0, 0, 15.1]]), "capsule"),
    "inertia not positive definite": (lambda r: body_entry(r, "capsule").update(inertia=[4.17, -15.1, 15.1]),
                                      "capsule"),
    "triangle inequality": (lambda r: body_entry(r, "capsule").update(inertia=[40.0, 15.1, 15.1]), "capsule"),
    "unknown parent": (lambda r: body_entry(r, "canopy").update(parent="wing"), "canopy"),
    "cycle": (lambda r: body_entry(r, "harness_l").update(parent="lines_l"), "harness_l"),
    "zero joint axis": (lambda r: body_entry(r, "harness_r").update(axis=[0.0, 0.0, 0.0]), "harness_r"),
    "zero second axis": (lambda r: body_entry(r, "riser_r").update(axis2=[0.0, 0.0, 0.0]), "riser_r"),
    "unknown joint type": (lambda r: body_entry(r, "lines_l").update(joint="wobbly"), "wobbly"),
}


@pytest.mark.parametrize("case", BAD_MODELS)
def test_bad_model_raises_naming_the_body(case):
    change, name = BAD_MODELS[case]
    with pytest.raises(ac.ModelFileError, match=f"'{name}'"):
        load_model(spoil(change))


def test_bad_builder_input_raises_model_error():
    b = ac.ModelBuilder()
    with pytest.raises(ac.ModelError, match="'box'.*mass"):
        b.add_body("box", "world", "free", np.eye(3), np.zeros(3), -1.0, np.zeros(3), np.eye(3))
    with pytest.raises(ac.ModelError, match="'box'.*symmetric"):
        b.add_body("box", "world", "free", np.eye(3), np.zeros(3), 1.0, np.zeros(3), np.triu(np.ones((3, 3))))
    with pytest.raises(ac.ModelError, match="'arm'.*unknown parent 'box'"):
        b.add_body("arm", "box", "revolute", np.eye(3), np.zeros(3), 1.0, np.zeros(3), np.eye(3))


def test_bad_configuration_raises_naming_the_joint():
    model = ac.alex_model()
    data = model.create_data()
    q, v, a = random_state(model, np.random.default_rng(3))
    with pytest.raises(ac.ModelError, match=r"q has size 21.*joint 'lines_r'"):
        ac.rnea(model, data, q[:-1], v, a)
    with pytest.raises(ac.ModelError, match=r"q has size 23.*last joint 'lines_r'"):
        ac.crba(model, data, np.r_[q, 0.0])
    with pytest.raises(ac.ModelError, match=r"v has size 18.*joint 'lines_r'"):
        ac.aba(model, data, q, v[:-1], a)
    bad = q.copy()
    i = model.body(model.body_index("lines_l"))["idx_q"]
    bad[i:i + 4] *= 1.1
    for call in (lambda: ac.rnea(model, data, bad, v, a), lambda: ac.crba(model, data, bad),
                 lambda: ac.aba(model, data, bad, v, a), lambda: ac.integrate(model, bad, v),
                 lambda: ac.forward_kinematics(model, data, bad)):
        with pytest.raises(ac.ModelError, match="joint 'lines_l'.*unit quaternion"):
            call()
    bad = q.copy()
    bad[3:7] = 0.0
    with pytest.raises(ac.ModelError, match="joint 'capsule'"):
        ac.crba(model, data, bad)
    v_nan = v.copy()
    v_nan[6] = np.nan
    with pytest.raises(ac.ModelError, match="joint 'harness_l'"):
        ac.rnea(model, data, q, v_nan, a)


def test_misuse_raises_instead_of_crashing():
    model = ac.alex_model()
    other = random_tree(np.random.default_rng(1), n=4)
    q, v, a = random_state(model, np.random.default_rng(2))
    with pytest.raises(ac.ModelError, match="another model"):
        ac.rnea(model, other.create_data(), q, v, a)
    data = model.create_data()
    with pytest.raises(ac.ModelError, match="out of range"):
        ac.point_position(data, model.nbodies, np.zeros(3))
    with pytest.raises(ac.ModelError, match="out of range"):
        ac.body_jacobian(model, data, -1)
    with pytest.raises(ac.ModelError, match="fext"):
        ac.rnea(model, data, q, v, a, np.zeros((3, 6)))
    with pytest.raises(ac.ModelError, match="reference frame"):
        ac.body_jacobian(model, data, 0, "sideways")


# --- model text format and pickling ----------------------------------------------

def test_model_text_round_trip_and_pickle(tmp_path):
    rng = np.random.default_rng(8)
    for name, model in models(rng):
        text = ac.serialize_model(model)
        for copy_ in (ac.deserialize_model(text), pickle.loads(pickle.dumps(model))):
            assert ac.serialize_model(copy_) == text, name
        path = tmp_path / f"{name}.model"
        model.save(path)
        loaded = ac.Model.load(path)
        q, v, a = random_state(model, rng)
        d0, d1 = model.create_data(), loaded.create_data()
        assert np.array_equal(ac.rnea(model, d0, q, v, a), ac.rnea(loaded, d1, q, v, a)), name
        assert loaded.body_names == model.body_names


def test_model_text_errors_name_the_line(tmp_path):
    text = ac.serialize_model(ac.alex_model())
    lines = text.splitlines()
    k = next(i for i, l in enumerate(lines) if l.strip().startswith("mass"))
    lines[k] = "  mass -5"
    with pytest.raises(ac.ModelError, match=rf"line {k - 6}.*body 'capsule'.*mass"):
        ac.deserialize_model("\n".join(lines))
    lines[k] = "  mass five"
    with pytest.raises(ac.ModelError, match=rf"line {k + 1}: 'mass' needs 1 numbers"):
        ac.deserialize_model("\n".join(lines))
    with pytest.raises(ac.ModelError, match="line 1"):
        ac.deserialize_model("not a model")
    path = tmp_path / "broken.model"
    path.write_text("\n".join(text.splitlines()[:30]) + "\n")   # cut after a whole line
    with pytest.raises(ac.ModelError, match="broken.model.*end of text"):
        ac.Model.load(path)
    with pytest.raises(ac.ModelError, match="cannot open"):
        ac.Model.load(tmp_path / "absent.model")


# --- MuJoCo loads the MJCF export: same M and bias forces ------------------------

def to_mujoco_state(model, q, v):
    """alexcore (q, v) as MuJoCo (qpos, qvel, T) with qvel = T v: quaternions w first,
    a free joint's linear velocity in the world frame instead of the body frame."""
    qpos, qvel = q.copy(), v.copy()
    T = np.eye(model.nv)
    for i in range(model.nbodies):
        b = model.body(i)
        iq, iv = b["idx_q"], b["idx_v"]
        if b["joint"] in ("free", "spherical"):
            k = iq + (3 if b["joint"] == "free" else 0)
            qpos[k:k + 4] = np.r_[q[k + 3], q[k:k + 3]]
        if b["joint"] == "free":
            R = Rotation.from_quat(q[iq + 3:iq + 7]).as_matrix()
            T[iv:iv + 3, iv:iv + 3] = R
            qvel[iv:iv + 3] = R @ v[iv:iv + 3]
    return qpos, qvel, T


@pytest.mark.parametrize("k", range(4))
def test_mujoco_agrees_on_mass_matrix_and_bias_forces(k):
    rng = np.random.default_rng(30 + k)
    name, model = list(models(rng))[k]
    mj = mujoco.MjModel.from_xml_string(model.to_mjcf())
    assert (mj.nq, mj.nv) == (model.nq, model.nv), name
    md, data = mujoco.MjData(mj), model.create_data()
    for _ in range(3):
        q, v, _ = random_state(model, rng)
        md.qpos[:], md.qvel[:], T = to_mujoco_state(model, q, v)
        mujoco.mj_forward(mj, md)
        M_mj = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, md, M_mj)
        Tinv = np.linalg.inv(T)
        M = ac.crba(model, data, q)
        assert np.allclose(M_mj, Tinv.T @ M @ Tinv, rtol=0, atol=1e-9 * np.max(np.abs(M))), name
        # MuJoCo's bias is the force for zero qvel_dot; in alexcore's velocity
        # coordinates that is v_dot = -T^-1 T_dot v, nonzero on a free joint's
        # linear part: -(omega x v_linear), body frame.
        a = np.zeros(model.nv)
        for i in range(model.nbodies):
            b = model.body(i)
            if b["joint"] == "free":
                iv = b["idx_v"]
                a[iv:iv + 3] = -np.cross(v[iv + 3:iv + 6], v[iv:iv + 3])
        bias = Tinv.T @ ac.rnea(model, data, q, v, a)
        assert np.allclose(md.qfrc_bias, bias, rtol=0, atol=1e-9 * max(1.0, np.max(np.abs(bias)))), name
        if not np.any(a):
            assert np.allclose(md.qfrc_bias, ac.nonlinear_effects(model, data, q, v), atol=1e-9), name
