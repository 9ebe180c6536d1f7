"""RNEA, CRBA, ABA, energies and the configuration space against Pinocchio,
on the ALEX tree and random trees of every joint type (handed over by MJCF)."""
import numpy as np
import pinocchio as pin
import pytest

import alexcore as ac
from trees import JOINTS, random_state, random_tree


def to_pinocchio(model, tmp_path):
    path = tmp_path / "tree.xml"
    model.to_mjcf(path)
    pm = pin.buildModelFromMJCF(str(path))
    pm.gravity.linear[:] = model.gravity
    assert (pm.nq, pm.nv) == (model.nq, model.nv)
    return pm


def symmetric(upper):
    """A matrix of which Pinocchio fills the upper triangle (M, M^-1), both triangles filled."""
    return np.triu(upper) + np.triu(upper, 1).T


def relerr(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(1.0, np.max(np.abs(b)))


def models(rng):
    yield "alex", ac.alex_model()
    for k in range(6):
        yield f"random{k}", random_tree(rng, n=9, root=["free", "revolute", "spherical"][k % 3])
    yield "no-fixed", random_tree(rng, n=9, joints=["revolute", "prismatic", "universal", "spherical"])


@pytest.mark.parametrize("k", range(8))
def test_dynamics_agree_with_pinocchio(k, tmp_path):
    rng = np.random.default_rng(100 + k)
    name, model = list(models(rng))[k]
    pm = to_pinocchio(model, tmp_path)
    pd, data = pm.createData(), model.create_data()
    for _ in range(5):
        q, v, a = random_state(model, rng)
        assert relerr(ac.rnea(model, data, q, v, a), pin.rnea(pm, pd, q, v, a)) < 1e-9, name
        M = ac.crba(model, data, q)
        Mp = symmetric(pin.crba(pm, pd, q))
        assert relerr(M, Mp) < 1e-9, name
        assert np.allclose(M, M.T, atol=0)
        tau = rng.standard_normal(model.nv)
        assert relerr(ac.aba(model, data, q, v, tau), pin.aba(pm, pd, q, v, tau)) < 1e-9, name
        assert relerr(ac.nonlinear_effects(model, data, q, v), pin.nonLinearEffects(pm, pd, q, v)) < 1e-9
        assert abs(ac.kinetic_energy(model, data, q, v) - pin.computeKineticEnergy(pm, pd, q, v)) < 1e-9 * (
            1 + abs(pd.kinetic_energy))
        assert abs(ac.potential_energy(model, data, q) - pin.computePotentialEnergy(pm, pd, q)) < 1e-9 * (
            1 + abs(pd.potential_energy))
        assert relerr(ac.integrate(model, q, v), pin.integrate(pm, q, v)) < 1e-9
        q1 = ac.integrate(model, q, 0.5 * v)
        assert relerr(ac.difference(model, q, q1), pin.difference(pm, q, q1)) < 1e-9


def test_external_forces_agree_with_pinocchio(tmp_path):
    rng = np.random.default_rng(7)
    model = random_tree(rng, n=9, joints=["revolute", "prismatic", "universal", "spherical"])
    pm = to_pinocchio(model, tmp_path)
    pd, data = pm.createData(), model.create_data()
    q, v, a = random_state(model, rng)
    fext = rng.standard_normal((model.nbodies, 6))
    pin_f = [pin.Force.Zero()] + [pin.Force(f) for f in fext]   # joint 0 is Pinocchio's universe
    assert relerr(ac.rnea(model, data, q, v, a, fext), pin.rnea(pm, pd, q, v, a, pin_f)) < 1e-9
    tau = rng.standard_normal(model.nv)
    assert relerr(ac.aba(model, data, q, v, tau, fext), pin.aba(pm, pd, q, v, tau, pin_f)) < 1e-9


def test_aba_inverts_rnea_and_crba(rng):
    model = ac.alex_model()
    data = model.create_data()
    q, v, a = random_state(model, rng)
    tau = ac.rnea(model, data, q, v, a)
    assert np.allclose(ac.aba(model, data, q, v, tau), a, atol=1e-9)
    M = ac.crba(model, data, q)
    h = ac.nonlinear_effects(model, data, q, v)
    assert np.allclose(M @ a + h, tau, atol=1e-9)
    assert np.all(np.linalg.eigvalsh(M) > 0)
