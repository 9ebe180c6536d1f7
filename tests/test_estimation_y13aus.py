"""y13aus (Jategaonkar's chapter-5 test case 2): simulated lateral-directional responses with
turbulence. Output error leaves coloured residuals; filter error leaves white innovations."""
import functools

import numpy as np

import alexcore as ac
from reference_models import Y13_DERIVATIVES, y13aus_data, y13aus_model


@functools.lru_cache(maxsize=1)
def fits(shared):
    t, u, y = y13aus_data(shared)
    oe = ac.fit(y13aus_model(), t, u, y, progress=False)
    fe = ac.fit(y13aus_model(), t, u, y, method="filter-error", process_noise={"p": 0.02, "r": 0.02},
                tolerance=1e-5, progress=False)
    return oe, fe


def test_filter_error_leaves_white_innovations_where_output_error_does_not(shared):
    oe, fe = fits(shared)
    assert oe.converged and fe.converged
    assert fe.cost < oe.cost
    # Output error: every channel fails the portmanteau test by far.
    assert all(c.ljung_box_p < 1e-10 for c in oe.channels.values())
    # Filter error: none does at the 1 % level.
    assert all(c.ljung_box_p > 0.01 for c in fe.channels.values()), {n: c.ljung_box_p for n, c in fe.channels.items()}
    assert all(fe.process_noise[s] > 0.05 for s in ("p", "r"))


def test_filter_error_derivatives_are_plausible_and_not_turbulence_biased(shared):
    oe, fe = fits(shared)
    p = {n: e.value for n, e in fe.parameters.items()}
    # Roll damping, aileron power, yaw damping, rudder power, side force from v: the usual signs.
    assert p["Lp"] < -3 and p["Lda"] < -10 and p["Nr"] < 0 and p["Ndr"] < -1 and p["Yv"] < 0
    # Output error absorbs the turbulence into the derivatives: its Lda and Lp are far off.
    assert abs(oe.parameters["Lda"].value - p["Lda"]) > 5 * fe.parameters["Lda"].std
    assert all(np.isfinite(fe.parameters[n].std) for n in Y13_DERIVATIVES)
