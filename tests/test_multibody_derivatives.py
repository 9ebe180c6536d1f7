"""Analytical derivatives of RNEA and ABA against Pinocchio's and against central differences,
on the ALEX tree and random trees of every joint type, with and without external forces."""
import numpy as np
import pinocchio as pin
import pytest

import alexcore as ac
from test_multibody_pinocchio import models, relerr, symmetric
from trees import pinocchio_chain, random_state, random_tree


def external_forces(model, pm, rng):
    """Random body forces (body frames), and the same as Pinocchio's per-joint list: none on a
    body welded by a fixed joint, nor on the middle body of a universal joint."""
    fext = rng.standard_normal((model.nbodies, 6))
    pin_f = [pin.Force.Zero() for _ in range(pm.njoints)]
    for i in range(model.nbodies):
        if model.body(i)["joint"] == "fixed":
            fext[i] = 0.0
        else:
            pin_f[pm.getJointId(model.body(i)["name"])] = pin.Force(fext[i])
    return fext, pin_f


@pytest.mark.parametrize("k", range(8))
def test_rnea_and_aba_derivatives_agree_with_pinocchio(k):
    rng = np.random.default_rng(300 + k)
    name, model = list(models(rng))[k]
    pm = pinocchio_chain(model)
    pd, data = pm.createData(), model.create_data()
    for with_fext in (False, True):
        q, v, a = random_state(model, rng)
        fext, pin_fext = external_forces(model, pm, rng) if with_fext else (None, None)
        extra = (pin_fext,) if with_fext else ()
        assert relerr(ac.rnea(model, data, q, v, a, fext), pin.rnea(pm, pd, q, v, a, *extra)) < 1e-9, name
        dq, dv, da = ac.rnea_derivatives(model, data, q, v, a, fext)
        pdq, pdv, pda = pin.computeRNEADerivatives(pm, pd, q, v, a, *extra)
        assert relerr(dq, pdq) < 1e-8, (name, with_fext)
        assert relerr(dv, pdv) < 1e-8, (name, with_fext)
        assert relerr(da, symmetric(pda)) < 1e-8, (name, with_fext)
        assert np.array_equal(da, da.T)

        tau = rng.standard_normal(model.nv)
        ddq_dq, ddq_dv, ddq_dtau = ac.aba_derivatives(model, data, q, v, tau, fext)
        pin.computeABADerivatives(pm, pd, q, v, tau, *extra)
        assert relerr(ddq_dq, pd.ddq_dq) < 1e-8, (name, with_fext)
        assert relerr(ddq_dv, pd.ddq_dv) < 1e-8, (name, with_fext)
        assert relerr(ddq_dtau, symmetric(pd.Minv)) < 1e-8, (name, with_fext)


def jacobian(f, n, h=1e-6):
    """Central differences of f(d) at d = 0, d in R^n."""
    e = np.eye(n)
    return np.column_stack([(f(h * e[i]) - f(-h * e[i])) / (2 * h) for i in range(n)])


@pytest.mark.parametrize("root", ["free", "spherical", "revolute"])
def test_derivatives_match_central_differences_in_the_tangent_space(root, rng):
    model = random_tree(rng, n=7, root=root)
    data = model.create_data()
    q, v, a = random_state(model, rng)
    fext = rng.standard_normal((model.nbodies, 6))
    tau = rng.standard_normal(model.nv)
    dq, dv, da = (x.copy() for x in ac.rnea_derivatives(model, data, q, v, a, fext))

    def rnea(dq_=0, dv_=0, da_=0):
        return ac.rnea(model, data, ac.integrate(model, q, np.zeros(model.nv) + dq_), v + dv_, a + da_, fext)

    n = model.nv
    scale = max(1.0, np.abs(dq).max())
    assert np.abs(jacobian(lambda d: rnea(dq_=d), n) - dq).max() < 1e-6 * scale
    assert np.abs(jacobian(lambda d: rnea(dv_=d), n) - dv).max() < 1e-6 * scale
    assert np.abs(jacobian(lambda d: rnea(da_=d), n) - da).max() < 1e-6 * scale

    ddq_dq, ddq_dv, minv = (x.copy() for x in ac.aba_derivatives(model, data, q, v, tau, fext))

    def aba(dq_=0, dv_=0, dt_=0):
        return ac.aba(model, data, ac.integrate(model, q, np.zeros(model.nv) + dq_), v + dv_, tau + dt_, fext)

    scale = max(1.0, np.abs(ddq_dq).max())
    assert np.abs(jacobian(lambda d: aba(dq_=d), n) - ddq_dq).max() < 1e-6 * scale
    assert np.abs(jacobian(lambda d: aba(dv_=d), n) - ddq_dv).max() < 1e-6 * scale
    assert np.abs(jacobian(lambda d: aba(dt_=d), n) - minv).max() < 1e-6 * scale
    assert np.allclose(minv @ ac.crba(model, data, q), np.eye(n), atol=1e-9)


def test_derivative_arguments_are_checked():
    model = ac.alex_model()
    data = model.create_data()
    q, v = ac.neutral(model), np.zeros(model.nv)
    with pytest.raises(ac.ModelError, match="a "):
        ac.rnea_derivatives(model, data, q, v, np.zeros(model.nv + 1))
    with pytest.raises(ac.ModelError, match="fext"):
        ac.aba_derivatives(model, data, q, v, v, np.zeros((2, 6)))
    with pytest.raises(ac.ModelError, match="data"):
        ac.rnea_derivatives(model, "data", q, v, v)
